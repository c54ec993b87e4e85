//! Fuzz target: scene-file parsing, checking, building and rendering a tiny frame must never panic.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use softgpu::Renderer;
use softgpu_scene::scene_file::SceneDocument;

/// One single-threaded renderer for the whole run (making one per input would dominate).
fn renderer() -> &'static Renderer {
    static RENDERER: OnceLock<Renderer> = OnceLock::new();
    RENDERER.get_or_init(|| Renderer::new(1).expect("a one-thread renderer"))
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // A directory that does not exist: every file the scene refers to is missing (an error).
    let Ok(doc) = SceneDocument::parse(text, Path::new("/nonexistent/fuzz/scene.toml")) else {
        return;
    };
    let _ = doc.name();
    let Ok(scene) = doc.scene(Some((32, 18)), 0) else {
        return;
    };
    let _ = scene.render(renderer());
});
