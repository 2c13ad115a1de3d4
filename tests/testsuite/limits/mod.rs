//! Bad input and bounded resources: every refusal is one clear line naming the file, and
//! nothing runs away with memory (checked under an address-space limit).

mod bad_input;
mod bounded_memory;
mod parameters;
mod streaming;
