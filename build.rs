//! Compiles `proto/` with protox (pure Rust, no system protoc) and generates
//! the tonic service; the encoded descriptor set goes next to it for gRPC
//! reflection.

use prost::Message;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let proto = "proto/marcopolo/v1/marcopolo.proto";
    println!("cargo:rerun-if-changed={proto}");
    let fds = protox::compile([proto], ["proto"])?;
    let out = std::path::PathBuf::from(std::env::var("OUT_DIR")?);
    std::fs::write(out.join("marcopolo_descriptor.bin"), fds.encode_to_vec())?;
    // `Field` is coded by hand, its floats as one block
    // (src/service/field_message.rs); the wire format is prost's.
    tonic_prost_build::configure()
        .extern_path(".marcopolo.v1.Field", "crate::service::wire::Field")
        // Moved into the reply without a copy (a `Bytes` owning the vector).
        .bytes(".marcopolo.v1.SensorObservation.window_little_endian")
        .compile_fds(fds)?;
    Ok(())
}
