//! ROS 2 messages as they travel in MCAP bags: CDR-encoded payloads of the message types
//! terrabench maps, their `ros2msg` schema texts, and helpers to encode and decode them.
//! The synthetic generator encodes them with serde (the `cdr` crate); the MCAP importer
//! reads the fields it keeps in place (`fields`), checked against the serde decoder on
//! every type, so the two can never disagree on a layout.

pub(crate) mod fields;
pub mod msgs;

pub use msgs::*;

/// Encodes a message as CDR little-endian with its 4-byte encapsulation header, as ROS 2
/// (and Python's `mcap_ros2`) write it.
pub fn encode<T: serde::Serialize>(msg: &T) -> Vec<u8> {
    cdr::serialize::<_, _, cdr::CdrLe>(msg, cdr::Infinite)
        .expect("in-memory CDR encoding cannot fail")
}

/// Decodes a CDR payload (with its encapsulation header); the error says what is wrong.
pub fn decode<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T, String> {
    cdr::deserialize::<T>(bytes).map_err(|e| format!("malformed CDR: {e}"))
}
