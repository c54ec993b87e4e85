//! Shared by the asset tests: where the third-party test assets are, and hand-made PNG chunks.
#![allow(dead_code)] // each test binary uses part of it

use std::path::PathBuf;

/// The shared assets directory: `shared/assets` beside the repository, or `SOFTGPU_ASSETS`;
/// `marker` is a sub-directory that must exist there. Panics naming both places when missing.
pub fn assets_with(marker: &str) -> PathBuf {
    let beside = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/assets"));
    if beside.join(marker).is_dir() {
        return beside;
    }
    let env = std::env::var_os("SOFTGPU_ASSETS").map(PathBuf::from);
    match env {
        Some(dir) if dir.join(marker).is_dir() => dir,
        _ => panic!(
            "test assets not found: tried {} (shared/assets beside the repository) and SOFTGPU_ASSETS = {:?}",
            beside.display(),
            env
        ),
    }
}

/// CRC-32 (IEEE) of `bytes`, as PNG chunks carry it.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
        }
    }
    !crc
}

/// Appends a PNG chunk (length, kind, data, CRC) to `out`.
pub fn png_chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend((data.len() as u32).to_be_bytes());
    let mut body = kind.to_vec();
    body.extend(data);
    out.extend(&body);
    out.extend(crc32(&body).to_be_bytes());
}
