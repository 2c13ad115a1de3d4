//! What a ROS 1 bag's chunks hold, as the reader hands it on: connections (a topic with
//! its message type and definition) and the messages recorded on them.

/// A connection: a topic with its message type and definition.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) struct Connection {
    /// Topic.
    pub topic: String,
    /// Message type (`sensor_msgs/Imu`).
    pub msg_type: String,
    /// The `message_definition` text.
    pub definition: String,
}

/// One message: its connection id, record time and serialized bytes.
pub(super) struct Message<'a> {
    /// Connection id.
    pub conn: u32,
    /// Record (log) time, ns since the epoch.
    pub time_ns: i64,
    /// Serialized message.
    pub data: &'a [u8],
}

/// The visitor every message goes to, with its connection.
pub(super) type Visit<'v, E> = dyn FnMut(&Connection, &Message) -> Result<(), E> + 'v;
