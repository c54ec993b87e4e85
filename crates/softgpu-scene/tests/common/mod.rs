//! Shared by the asset tests: where the third-party test assets are.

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
