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
    // Little-endian field values decode as a slice of the received buffer,
    // not a copy (`bytes::Bytes` instead of `Vec<u8>`).
    tonic_prost_build::configure()
        .bytes(".marcopolo.v1.Field.little_endian_values")
        .compile_fds(fds)?;
    Ok(())
}
