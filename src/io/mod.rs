//! File formats marcopolo writes for other tools (NumPy arrays).

pub mod npy;
