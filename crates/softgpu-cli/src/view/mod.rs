//! `softgpu view`: a window that renders a scene in real time, with an orbit camera, a movable
//! light, keys that switch technique variants, a HUD and screenshots (contract: shared CLI.md).
//!
//! Each frame: build the scene if the variant or light changed, move its camera ([`orbit`]),
//! render, draw the [`hud`], present it to the window ([`x11_window`]); screenshots read the
//! presented pixels back from the X server.

mod hooks;
mod hud;
mod orbit;
mod texture_filter;
mod x11_window;

use std::path::{Path, PathBuf};
use std::time::Instant;

use softgpu::{FrameStats, Renderer};
use softgpu_scene::builtin::builtin_variants;
use softgpu_scene::image::write_png_rgba8;
use softgpu_scene::Scene;

use crate::{SceneSource, UserError};
use hooks::{builder_takes_camera, light_hook, scene_with_light, LightHook};
use orbit::{Orbit, OrbitRig};
use texture_filter::{force_filter, FILTER_MODES};
use x11_window::{Input, Window};

/// The options of `softgpu view`.
pub struct ViewOptions {
    /// The scene argument.
    pub scene: String,
    /// `--size`.
    pub size: Option<(u32, u32)>,
    /// `--screenshot`: where to save the presented window buffer after `frames` frames.
    pub screenshot: Option<PathBuf>,
    /// `--frames`.
    pub frames: Option<u32>,
    /// `--keys`: key names sent to the window after the first frame.
    pub keys: Option<String>,
    /// `--no-hud`.
    pub no_hud: bool,
}

/// Dedicated keys that jump between named sibling variants (the built-ins' own names): the
/// group holding the current scene is cycled.
const VARIANT_KEYS: &[(&str, &str, &[&[&str]])] = &[
    ("b", "bias", &[&["sm-bias-acne", "sm-bias-peter-pan", "sm-bias-right"]]),
    (
        "f",
        "filter",
        &[
            &["sm-williams", "sm-pcf-2x2", "sm-pcf-4x4", "sm-soft"],
            &["bump-filter-average", "bump-filter-toksvig", "bump-filter-truth"],
            &["env-reflect-vertex", "env-reflect-fragment"],
        ],
    ),
    ("n", "normalization", &[&["normalize-cubemap", "normalize-newton", "normalize-exact"]]),
    ("z", "counting", &[&["sv-zpass", "sv-zfail"], &["sv-two-sided", "sv-two-pass"]]),
];

/// The key help lines of the HUD.
const HELP: [&str; 2] = [
    "TAB/PGUP VARIANT  S SV-SM  B BIAS  F FILTER  N NORMALIZE  Z COUNT",
    "ARROWS/DRAG ORBIT  +- DOLLY  HOME  L/K LIGHT  M TEX FILTER  H HUD  P SHOT",
];

/// What the keys control.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewState {
    /// The built-in name shown (for built-ins).
    pub variant: Option<String>,
    /// Camera.
    pub orbit: Orbit,
    /// Light steps (see [`LightHook`]).
    pub light_step: i32,
    /// The forced texture filter (an index into [`FILTER_MODES`]), or `None` for the scene's own.
    pub filter: Option<usize>,
    /// HUD shown.
    pub hud: bool,
    /// Screenshots asked for by the screenshot key, not yet written.
    pub screenshots_due: u32,
    /// The window should close.
    pub quit: bool,
    /// The scene must be rebuilt (variant or light changed).
    pub rebuild: bool,
    /// The last key's effect, for the HUD.
    pub message: String,
}

/// Orbit step of an arrow key, radians.
const ORBIT_STEP: f32 = 0.2;

/// The next (`forward`) or previous name of `list` after `current`, or `None` when `current` is
/// not in it.
fn cycle<'a>(list: &[&'a str], current: &str, forward: bool) -> Option<&'a str> {
    let i = list.iter().position(|n| *n == current)?;
    let n = list.len();
    Some(list[if forward { (i + 1) % n } else { (i + n - 1) % n }])
}

impl ViewState {
    fn new(variant: Option<String>, hud: bool) -> Self {
        ViewState {
            variant,
            orbit: Orbit::default(),
            light_step: 0,
            filter: None,
            hud,
            screenshots_due: 0,
            quit: false,
            rebuild: true,
            message: String::new(),
        }
    }

    fn switch_to(&mut self, name: &str, why: &str) {
        if self.variant.as_deref() != Some(name) {
            self.variant = Some(name.to_string());
            self.light_step = 0;
            self.rebuild = true;
        }
        self.message = format!("{why}: {name}");
    }

    /// Applies one input (the same handler for typed keys, `--keys` and the mouse).
    pub fn handle(&mut self, input: &Input) {
        match input {
            Input::Close => self.quit = true,
            Input::Drag(dx, dy) => {
                self.orbit.yaw += dx * 0.01;
                self.orbit.pitch = (self.orbit.pitch + dy * 0.01).clamp(-1.4, 1.4);
            }
            Input::Wheel(w) => self.orbit.dolly = (self.orbit.dolly + 0.1 * w).clamp(-4.0, 0.9),
            Input::Key(key) => self.key(key),
        }
    }

    fn key(&mut self, key: &str) {
        let current = self.variant.clone().unwrap_or_default();
        match key {
            "Escape" | "q" => self.quit = true,
            "Tab" | "v" | "Next" | "Prior" | "ISO_Left_Tab" => {
                let forward = !matches!(key, "Prior" | "ISO_Left_Tab");
                match builtin_variants(&current).and_then(|family| cycle(&family, &current, forward)) {
                    Some(next) => self.switch_to(next, "variant"),
                    None => self.message = "no variants (not a built-in)".into(),
                }
            }
            "s" => {
                let target = if current.starts_with("sv-") {
                    Some("sm-williams")
                } else if current.starts_with("sm-") {
                    Some("sv-zfail")
                } else {
                    None
                };
                match target {
                    Some(t) => self.switch_to(t, "shadows"),
                    None => self.message = "s: only for shadow scenes".into(),
                }
            }
            "Left" => self.orbit.yaw -= ORBIT_STEP,
            "Right" => self.orbit.yaw += ORBIT_STEP,
            "Up" => self.orbit.pitch = (self.orbit.pitch - ORBIT_STEP).clamp(-1.4, 1.4),
            "Down" => self.orbit.pitch = (self.orbit.pitch + ORBIT_STEP).clamp(-1.4, 1.4),
            "plus" | "equal" | "KP_Add" => self.orbit.dolly = (self.orbit.dolly + 0.1).clamp(-4.0, 0.9),
            "minus" | "KP_Subtract" => self.orbit.dolly = (self.orbit.dolly - 0.1).clamp(-4.0, 0.9),
            "Home" | "r" => {
                self.orbit = Orbit::default();
                self.message = "camera reset".into();
            }
            "l" | "k" => {
                self.light_step += if key == "l" { 1 } else { -1 };
                self.rebuild = true;
            }
            "m" => {
                self.filter = match self.filter {
                    None => Some(0),
                    Some(i) if i + 1 < FILTER_MODES.len() => Some(i + 1),
                    Some(_) => None,
                };
                self.rebuild = true;
            }
            "h" => self.hud = !self.hud,
            "p" | "F12" => self.screenshots_due += 1,
            _ => {
                if let Some((_, what, groups)) = VARIANT_KEYS.iter().find(|(k, _, _)| *k == key) {
                    match groups.iter().find_map(|g| cycle(g, &current, true)) {
                        Some(next) => self.switch_to(next, what),
                        None => self.message = format!("{key}: no {what} variants here"),
                    }
                }
            }
        }
    }
}

/// True when a display is named in the environment.
fn display_name() -> Result<String, UserError> {
    let x = std::env::var("DISPLAY").ok().filter(|d| !d.is_empty());
    let wayland = std::env::var("WAYLAND_DISPLAY").ok().filter(|d| !d.is_empty());
    match (x, wayland) {
        (Some(x), _) => Ok(x),
        (None, Some(_)) => Err(UserError(
            "no X display: WAYLAND_DISPLAY is set but DISPLAY is not; the viewer needs X11 (XWayland)".into(),
        )),
        (None, None) => Err(UserError(
            "no display: DISPLAY and WAYLAND_DISPLAY are unset (run under a desktop or Xvfb, or use `softgpu render`)"
                .into(),
        )),
    }
}

/// How a built scene's camera follows the orbit.
enum Camera {
    /// Its main pass's fixed-function programs are moved each frame.
    Programs(OrbitRig),
    /// Its builder took this orbit (shadow-map worlds); another orbit rebuilds it.
    Builder(Orbit),
    /// It cannot move, and why.
    Fixed(&'static str),
}

/// A built frame and how its camera moves.
struct Built {
    scene: Scene,
    camera: Camera,
    /// Texture units whose filter the viewer forced.
    filtered_units: usize,
}

fn build(source: &SceneSource, size: (u32, u32), state: &ViewState) -> Result<Built, UserError> {
    let (mut scene, camera) = if builder_takes_camera(source) {
        (scene_with_light(source, size, state.light_step, state.orbit)?, Camera::Builder(state.orbit))
    } else {
        let scene = scene_with_light(source, size, state.light_step, Orbit::default())?;
        let camera = match OrbitRig::of(&scene) {
            Ok(rig) => Camera::Programs(rig),
            Err(why) => Camera::Fixed(why),
        };
        (scene, camera)
    };
    let filtered_units = state.filter.map_or(0, |i| force_filter(&mut scene, FILTER_MODES[i]));
    Ok(Built { scene, camera, filtered_units })
}

/// The first unused `softgpu-view-NNNN.png` in the current directory.
fn next_screenshot_path() -> PathBuf {
    (0..10_000)
        .map(|n| PathBuf::from(format!("softgpu-view-{n:04}.png")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| PathBuf::from("softgpu-view-9999.png"))
}

fn save(path: &Path, size: (u32, u32), rgba: &[u8]) -> Result<(), UserError> {
    write_png_rgba8(path, size.0, size.1, rgba).map_err(|e| UserError(format!("{}: cannot write: {e}", path.display())))
}

/// The HUD's lines for this frame.
fn hud_lines(
    name: &str,
    state: &ViewState,
    built: &Built,
    hook: LightHook,
    stats: &FrameStats,
    frame_ms: f64,
) -> Vec<String> {
    let total = stats.total();
    let variants = state
        .variant
        .as_deref()
        .and_then(|v| builtin_variants(v).map(|f| (f.iter().position(|n| *n == v).unwrap_or(0) + 1, f.len())));
    let mut lines = vec![match variants {
        Some((i, n)) => format!("{name}  ({i}/{n})"),
        None => name.to_string(),
    }];
    // The frame time is the smoothed time of the frames before this one (none before the first).
    let timing = if frame_ms > 0.0 {
        format!("{:.1} MS  {:.0} FPS", frame_ms, 1000.0 / frame_ms)
    } else {
        "FIRST FRAME".to_string()
    };
    lines.push(format!("{timing}  RENDER {:.1} MS  {} PASSES", stats.wall_ms, stats.passes.len()));
    lines.push(format!(
        "TRIS {}  CULLED {}  FRAGS {}  PASSED {}",
        total.primitives_submitted, total.primitives_culled, total.fragments_rasterized, total.fragments_passed
    ));
    lines.push(format!(
        "DEPTH-FAIL {}  STENCIL-W {}  BLENDED {}  TEXELS {}",
        total.depth_fail,
        total.stencil_writes,
        total.blended_writes,
        total.texel_fetches.iter().sum::<u64>()
    ));
    lines.push(match &built.camera {
        Camera::Fixed(why) => why.to_string(),
        _ if state.orbit.is_home() => "CAMERA AS BUILT (ARROWS ORBIT)".to_string(),
        _ => format!(
            "CAMERA YAW {:.0} PITCH {:.0} DOLLY {:.1}",
            state.orbit.yaw.to_degrees(),
            state.orbit.pitch.to_degrees(),
            state.orbit.dolly
        ),
    });
    lines.push(match hook {
        LightHook::RigTurn | LightHook::WorldTurn => {
            format!("LIGHT TURN {:.0}", hooks::TURN_DEGREES * state.light_step as f32)
        }
        LightHook::AnimationFrame => format!("LIGHT: FRAME {}", state.light_step.max(0)),
        LightHook::Fixed => "LIGHT FIXED (NO BUILDER PARAMETER)".into(),
    });
    if let Some(i) = state.filter {
        lines.push(format!("TEX FILTER {} ON {} UNITS", FILTER_MODES[i].name, built.filtered_units));
    }
    if !state.message.is_empty() {
        lines.push(state.message.clone());
    }
    lines.extend(HELP.iter().map(|h| h.to_string()));
    lines
}

/// Runs the viewer.
pub fn view(options: ViewOptions, renderer: &Renderer) -> Result<(), UserError> {
    if options.screenshot.is_some() != options.frames.is_some() {
        return Err(UserError("--screenshot FILE and --frames N go together".into()));
    }
    if options.frames == Some(0) {
        return Err(UserError("--frames must be at least 1 (got 0)".into()));
    }
    let keys: Vec<String> = options
        .keys
        .as_deref()
        .map(|k| k.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect())
        .unwrap_or_default();
    if !keys.is_empty() && options.frames.is_some_and(|f| f < 2) {
        return Err(UserError("--keys are sent after the first frame: --frames must be at least 2".into()));
    }
    if let Some(path) = &options.screenshot {
        if path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() != Some("png") {
            return Err(UserError(format!("{}: the screenshot must be a .png file", path.display())));
        }
    }
    let display = display_name()?;
    let source = SceneSource::open(&options.scene)?;
    let first = source.frame(options.size, 0)?;
    let size = (first.framebuffer.width, first.framebuffer.height);
    let variant = match &source {
        SceneSource::Builtin(name) => Some(name.clone()),
        _ => None,
    };
    let mut state = ViewState::new(variant, !options.no_hud);
    let mut window = Window::open(&display, &format!("softgpu view {}", options.scene), size.0, size.1)
        .map_err(|e| UserError(format!("view: {e}")))?;

    let mut built: Option<Built> = None;
    let mut hook = light_hook(&source);
    let mut frame_ms = 0.0f64;
    let mut presented = 0u32;
    // Frame and render times after the first frame (which builds the scene), for the summary.
    let (mut timed_frames, mut timed_ms, mut timed_render_ms) = (0u32, 0.0f64, 0.0f64);
    loop {
        for input in window.poll() {
            state.handle(&input);
        }
        if state.quit {
            return Ok(());
        }
        let start = Instant::now();
        let camera_rebuild = matches!(&built, Some(Built { camera: Camera::Builder(o), .. }) if *o != state.orbit);
        if state.rebuild || built.is_none() || camera_rebuild {
            let variant_source;
            let current = match &state.variant {
                Some(name) => {
                    variant_source = SceneSource::Builtin(name.clone());
                    &variant_source
                }
                None => &source,
            };
            hook = light_hook(current);
            built = Some(build(current, size, &state)?);
            state.rebuild = false;
        }
        let frame = built.as_mut().expect("built above");
        if let Camera::Programs(rig) = &frame.camera {
            rig.apply(&mut frame.scene, state.orbit);
        }
        let (target, stats) = frame.scene.render(renderer)?;
        let mut rgba = target
            .read_rgba8_top_down()
            .ok_or_else(|| UserError(format!("scene '{}' has no colour buffer to show", frame.scene.name)))?;
        for p in rgba.chunks_exact_mut(4) {
            p[3] = 255;
        }
        if state.hud {
            let name = frame.scene.name.clone();
            let lines = hud_lines(&name, &state, frame, hook, &stats, frame_ms);
            hud::draw_hud(&mut rgba, size.0, size.1, &lines);
        }
        window.present(&rgba).map_err(|e| UserError(format!("view: {e}")))?;
        presented += 1;
        // The screenshot key saves the window once the keys before it have taken effect.
        while state.screenshots_due > 0 {
            state.screenshots_due -= 1;
            let path = next_screenshot_path();
            save(&path, size, &window.read_back().map_err(|e| UserError(format!("view: {e}")))?)?;
            state.message = format!("saved {}", path.display());
            eprintln!("view: saved {}", path.display());
        }
        let ms = start.elapsed().as_secs_f64() * 1000.0;
        frame_ms = if frame_ms == 0.0 { ms } else { 0.8 * frame_ms + 0.2 * ms };
        if presented > 1 {
            timed_frames += 1;
            timed_ms += ms;
            timed_render_ms += stats.wall_ms;
        }
        if presented == 1 {
            for key in &keys {
                window.send_key(key).map_err(|e| UserError(format!("--keys: {e}")))?;
            }
        }
        if let (Some(path), Some(frames)) = (&options.screenshot, options.frames) {
            if presented >= frames {
                // Keys still queued (a screenshot key) are handled before the final read-back.
                for input in window.poll() {
                    state.handle(&input);
                }
                let pixels = window.read_back().map_err(|e| UserError(format!("view: {e}")))?;
                for _ in 0..state.screenshots_due {
                    save(&next_screenshot_path(), size, &pixels)?;
                }
                save(path, size, &pixels)?;
                if timed_frames > 0 {
                    let n = f64::from(timed_frames);
                    eprintln!(
                        "view: {} {}x{}: {timed_frames} frames after the first, {:.2} ms a frame, {:.2} ms of it rendering",
                        built.as_ref().map_or("", |b| b.scene.name.as_str()),
                        size.0,
                        size.1,
                        timed_ms / n,
                        timed_render_ms / n
                    );
                }
                return Ok(());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(state: &mut ViewState, k: &str) {
        state.handle(&Input::Key(k.into()));
    }

    #[test]
    fn tab_cycles_the_family_and_wraps() {
        let family = builtin_variants("sv-parity").expect("a family");
        let mut state = ViewState::new(Some("sv-parity".into()), true);
        for expected in family.iter().skip(1).chain(family.first()) {
            state.rebuild = false;
            key(&mut state, "Tab");
            assert_eq!(state.variant.as_deref(), Some(*expected));
            assert!(state.rebuild);
        }
        key(&mut state, "Prior");
        assert_eq!(state.variant.as_deref(), family.last().copied());
    }

    #[test]
    fn dedicated_keys_step_through_named_variants_that_exist() {
        let all: Vec<&str> = softgpu_scene::builtin::builtins().iter().map(|b| b.name).collect();
        for (_, _, groups) in VARIANT_KEYS {
            for name in groups.iter().flat_map(|g| g.iter()) {
                assert!(all.contains(name), "{name} is not a built-in");
            }
        }
        let mut state = ViewState::new(Some("sm-bias-acne".into()), true);
        key(&mut state, "b");
        assert_eq!(state.variant.as_deref(), Some("sm-bias-peter-pan"));
        key(&mut state, "f");
        assert_eq!(state.variant.as_deref(), Some("sm-bias-peter-pan"), "no filter group holds it");
        assert!(state.message.contains("no filter"), "{}", state.message);
        key(&mut state, "s");
        assert_eq!(state.variant.as_deref(), Some("sv-zfail"));
        key(&mut state, "z");
        assert_eq!(state.variant.as_deref(), Some("sv-zpass"));
    }

    #[test]
    fn arrows_orbit_and_home_resets() {
        let mut state = ViewState::new(None, true);
        key(&mut state, "Left");
        key(&mut state, "Up");
        assert!(state.orbit.yaw < 0.0 && state.orbit.pitch < 0.0);
        assert!(!state.rebuild || state.variant.is_none());
        key(&mut state, "Home");
        assert!(state.orbit.is_home());
        for expected in (0..FILTER_MODES.len()).map(Some).chain([None]) {
            state.rebuild = false;
            key(&mut state, "m");
            assert_eq!(state.filter, expected);
            assert!(state.rebuild);
        }
        key(&mut state, "p");
        key(&mut state, "h");
        assert_eq!(state.screenshots_due, 1);
        assert!(!state.hud);
        key(&mut state, "Escape");
        assert!(state.quit);
    }
}
