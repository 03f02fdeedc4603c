//! Generates the gRPC code for proto/radarmap/v1/sensor_service.proto (and the
//! shared messages.proto it imports) with the protoc shipped by the
//! `protoc-bin-vendored` crate, so no system protoc is needed.
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR")?);
    let proto_root = manifest.join("../../proto");
    let service = proto_root.join("radarmap/v1/sensor_service.proto");
    let messages = proto_root.join("radarmap/v1/messages.proto");
    println!("cargo:rerun-if-changed={}", service.display());
    println!("cargo:rerun-if-changed={}", messages.display());
    let protoc = protoc_bin_vendored::protoc_bin_path()?;
    // SAFETY: build scripts are single-threaded; prost-build reads PROTOC.
    unsafe { std::env::set_var("PROTOC", protoc) };
    let out = PathBuf::from(std::env::var("OUT_DIR")?);
    tonic_prost_build::configure()
        // Raw and profile payloads as reference-counted bytes: encoded once per
        // frame, shared by every client.
        .bytes(".")
        .file_descriptor_set_path(out.join("radarmap_descriptor.bin"))
        .compile_protos(&[service], &[proto_root])?;
    Ok(())
}
