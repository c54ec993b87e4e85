//! `softgpu view` under Xvfb: its screenshot (read back from the X server) shows what `softgpu
//! render` renders, keys sent through the X server switch variants, orbit the camera and move the
//! light, the HUD stays in its corner; and without a display it exits 1 at once.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use softgpu_scene::image::read_png_rgba8;

const SIZE: &str = "320x180";

fn softgpu() -> Command {
    Command::new(env!("CARGO_BIN_EXE_softgpu"))
}

/// An Xvfb server on a display number it picked itself (-displayfd), killed on drop (also when a
/// test fails).
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "800x600x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb runs (Debian package xvfb; scripts/test.sh installs it)");
        let stdout = child.stdout.take().expect("piped stdout");
        let (send, receive) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = BufReader::new(stdout).read_line(&mut line);
            let _ = send.send(line);
        });
        // Xvfb writes its display number once it accepts connections.
        let line = receive.recv_timeout(Duration::from_secs(30)).unwrap_or_default();
        let number = line.trim();
        let guard = Xvfb { child, display: format!(":{number}") };
        assert!(!number.is_empty() && number.chars().all(|c| c.is_ascii_digit()), "Xvfb gave no display: {line:?}");
        guard
    }

    /// `softgpu view` on this display.
    fn view(&self, dir: &Path, args: &[&str]) -> Output {
        let output = softgpu()
            .arg("view")
            .args(args)
            .current_dir(dir)
            .env("DISPLAY", &self.display)
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .expect("softgpu runs");
        assert!(output.status.success(), "view {args:?} failed: {}", String::from_utf8_lossy(&output.stderr));
        output
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        // SIGTERM first, so that Xvfb removes its lock file and socket; SIGKILL if it lingers.
        let _ = Command::new("kill").arg(self.child.id().to_string()).status();
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A fresh directory under the system's temporary directory, removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("softgpu-view-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn pixels(path: &Path) -> (u32, u32, Vec<u8>) {
    read_png_rgba8(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `softgpu render builtin:NAME` at SIZE, as RGB with alpha 255 (the window has no alpha).
fn rendered(dir: &Path, name: &str) -> Vec<u8> {
    let out = dir.join(format!("render-{name}.png"));
    let status = softgpu()
        .args(["render", &format!("builtin:{name}"), "--size", SIZE, "-o"])
        .arg(&out)
        .status()
        .expect("softgpu runs");
    assert!(status.success());
    let (_, _, mut rgba) = pixels(&out);
    for p in rgba.chunks_exact_mut(4) {
        p[3] = 255;
    }
    rgba
}

/// The view screenshot of `args` (which must not hold --screenshot or --frames) after `frames`.
fn screenshot(x: &Xvfb, dir: &Path, label: &str, frames: u32, args: &[&str]) -> Vec<u8> {
    let file = format!("{label}.png");
    let frames = frames.to_string();
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["--size", SIZE, "--screenshot", &file, "--frames", &frames]);
    x.view(dir, &all);
    let (w, h, rgba) = pixels(&dir.join(&file));
    assert_eq!((w, h), (320, 180));
    rgba
}

/// The `sv-*` built-in after `name` in `softgpu list` order (Tab's next variant).
fn next_sv_variant(name: &str) -> String {
    let list = softgpu().arg("list").output().expect("softgpu runs");
    let names: Vec<String> = String::from_utf8_lossy(&list.stdout)
        .lines()
        .filter_map(|l| l.split('\t').next())
        .filter(|n| n.starts_with("sv-"))
        .map(str::to_string)
        .collect();
    names[names.iter().position(|n| n == name).expect("listed") + 1].clone()
}

fn differing_pixels(a: &[u8], b: &[u8]) -> Vec<(usize, usize)> {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .enumerate()
        .filter(|(_, (p, q))| p != q)
        .map(|(i, _)| (i % 320, i / 320))
        .collect()
}

#[test]
fn without_a_display_view_exits_1_at_once() {
    let start = Instant::now();
    let output = softgpu()
        .args(["view", "builtin:sv-zfail", "--screenshot", "never.png", "--frames", "2"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("softgpu runs");
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.starts_with("error: no display"), "{stderr}");
    assert!(start.elapsed() < Duration::from_secs(5), "took {:?}", start.elapsed());
    assert!(!Path::new("never.png").exists());
}

#[test]
fn an_unreachable_display_is_a_clear_error() {
    let output = softgpu()
        .args(["view", "builtin:sv-zfail"])
        .env("DISPLAY", ":64999")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("softgpu runs");
    assert_eq!(output.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("cannot open display ':64999'"), "{stderr}");
}

#[test]
fn the_window_shows_the_scene_and_a_tab_switches_to_the_next_variant() {
    let x = Xvfb::start();
    let dir = TempDir::new("variant");
    let shown = screenshot(&x, &dir.0, "shown", 2, &["builtin:sv-zfail", "--no-hud"]);
    let reference = rendered(&dir.0, "sv-zfail");
    assert_eq!(differing_pixels(&shown, &reference).len(), 0, "the window does not show `softgpu render`'s image");

    // Tab: the next scene of the family, in `softgpu list` order.
    let next = next_sv_variant("sv-zfail");
    let switched = screenshot(&x, &dir.0, "tab", 3, &["builtin:sv-zfail", "--no-hud", "--keys", "Tab"]);
    assert!(differing_pixels(&switched, &shown).len() > 320 * 180 / 20, "Tab did not change the image");
    assert_eq!(differing_pixels(&switched, &rendered(&dir.0, &next)).len(), 0, "Tab did not show {next}");

    // A dedicated variant key: s switches shadow volumes to shadow maps.
    let maps = screenshot(&x, &dir.0, "maps", 3, &["builtin:sv-zfail", "--no-hud", "--keys", "s"]);
    assert_eq!(differing_pixels(&maps, &rendered(&dir.0, "sm-williams")).len(), 0, "s did not show sm-williams");
}

#[test]
fn orbit_and_light_keys_move_the_view_and_return_home() {
    let x = Xvfb::start();
    let dir = TempDir::new("orbit");
    let reference = rendered(&dir.0, "sv-zfail");
    let turned = screenshot(&x, &dir.0, "left", 3, &["builtin:sv-zfail", "--no-hud", "--keys", "Left"]);
    assert!(differing_pixels(&turned, &reference).len() > 320 * 180 / 20, "Left did not orbit the camera");
    let lit = screenshot(&x, &dir.0, "light", 3, &["builtin:sv-zfail", "--no-hud", "--keys", "l,l"]);
    assert!(differing_pixels(&lit, &reference).len() > 320 * 180 / 50, "l did not move the light");
    assert!(differing_pixels(&lit, &turned).len() > 320 * 180 / 50);
    let home = screenshot(&x, &dir.0, "home", 3, &["builtin:sv-zfail", "--no-hud", "--keys", "Left,Up,Right,Down,l,k"]);
    assert_eq!(differing_pixels(&home, &reference).len(), 0, "orbit and light did not come back");

    // A shadow-map world orbits through its builder, programmed vertex stages and all.
    let reference = rendered(&dir.0, "sm-pcf-4x4");
    let turned = screenshot(&x, &dir.0, "pcf-left", 3, &["builtin:sm-pcf-4x4", "--no-hud", "--keys", "Left"]);
    assert!(differing_pixels(&turned, &reference).len() > 320 * 180 / 20, "Left did not orbit sm-pcf-4x4");
    let home = screenshot(&x, &dir.0, "pcf-home", 3, &["builtin:sm-pcf-4x4", "--no-hud", "--keys", "Left,Right"]);
    assert_eq!(differing_pixels(&home, &reference).len(), 0, "sm-pcf-4x4 did not come back");
}

#[test]
fn the_hud_stays_in_its_corner_and_the_screenshot_key_saves_the_window() {
    let x = Xvfb::start();
    let dir = TempDir::new("hud");
    let reference = rendered(&dir.0, "sm-pcf-2x2");
    let with_hud = screenshot(&x, &dir.0, "hud", 2, &["builtin:sm-pcf-2x2"]);
    let changed = differing_pixels(&with_hud, &reference);
    assert!(changed.len() > 2000, "no HUD drawn ({} pixels differ)", changed.len());
    // 8 lines (no message, no forced filter) of 9 pixels and 2-pixel margins: the top 76 rows.
    assert!(changed.iter().all(|&(_, y)| y < 76), "the HUD spills to row {:?}", changed.iter().map(|p| p.1).max());

    let shot = screenshot(&x, &dir.0, "after-p", 3, &["builtin:sm-pcf-2x2", "--no-hud", "--keys", "p"]);
    let (w, h, saved) = pixels(&dir.0.join("softgpu-view-0000.png"));
    assert_eq!((w, h), (320, 180));
    assert_eq!(differing_pixels(&saved, &reference).len(), 0, "the P screenshot is not the scene");
    assert_eq!(differing_pixels(&shot, &reference).len(), 0);
}

#[test]
fn the_m_key_forces_a_texture_filter_and_cycles_back() {
    let x = Xvfb::start();
    let dir = TempDir::new("filter");
    let reference = rendered(&dir.0, "bump-tangent-dot3");
    let nearest = screenshot(&x, &dir.0, "nearest", 3, &["builtin:bump-tangent-dot3", "--no-hud", "--keys", "m"]);
    assert!(differing_pixels(&nearest, &reference).len() > 320 * 180 / 50, "m did not change the filters");
    let presses = ["m"; 6].join(",");
    let own = screenshot(&x, &dir.0, "own", 3, &["builtin:bump-tangent-dot3", "--no-hud", "--keys", &presses]);
    assert_eq!(differing_pixels(&own, &reference).len(), 0, "six presses did not come back to the scene's filters");
}

/// A running interactive viewer, killed on drop if it has not exited.
struct Viewer(Child);

impl Drop for Viewer {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A client of the test's own on the Xvfb display that finds the viewer's window and types into
/// it with XTest (as a keyboard and mouse would).
struct Typist {
    xlib: x11_dl::xlib::Xlib,
    xtest: x11_dl::xtest::Xf86vmode,
    display: *mut x11_dl::xlib::Display,
}

impl Typist {
    fn open(display: &str) -> Typist {
        let xlib = x11_dl::xlib::Xlib::open().expect("libX11");
        let xtest = x11_dl::xtest::Xf86vmode::open().expect("libXtst (Debian: libxtst6)");
        let name = std::ffi::CString::new(display).expect("no NUL");
        // SAFETY: opening a display by name; checked for null.
        let display = unsafe { (xlib.XOpenDisplay)(name.as_ptr()) };
        assert!(!display.is_null(), "cannot open {display:?}");
        Typist { xlib, xtest, display }
    }

    /// The viewable top-level window titled `title`, waiting up to 60 s for it.
    fn window(&self, title: &str) -> std::os::raw::c_ulong {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            // SAFETY: XQueryTree/XFetchName results are read within their lengths and freed.
            unsafe {
                let root = (self.xlib.XDefaultRootWindow)(self.display);
                let (mut r, mut p, mut children, mut n) = (0, 0, std::ptr::null_mut(), 0);
                (self.xlib.XQueryTree)(self.display, root, &mut r, &mut p, &mut children, &mut n);
                let windows =
                    if children.is_null() { &[][..] } else { std::slice::from_raw_parts(children, n as usize) };
                for &w in windows {
                    let mut name = std::ptr::null_mut();
                    (self.xlib.XFetchName)(self.display, w, &mut name);
                    if name.is_null() {
                        continue;
                    }
                    let matches = std::ffi::CStr::from_ptr(name).to_string_lossy() == title;
                    (self.xlib.XFree)(name.cast());
                    let mut attributes: x11_dl::xlib::XWindowAttributes = std::mem::zeroed();
                    (self.xlib.XGetWindowAttributes)(self.display, w, &mut attributes);
                    if matches && attributes.map_state == x11_dl::xlib::IsViewable {
                        (self.xlib.XFree)(children.cast());
                        return w;
                    }
                }
                if !children.is_null() {
                    (self.xlib.XFree)(children.cast());
                }
            }
            assert!(Instant::now() < deadline, "no window titled {title:?}");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Gives `window` the keyboard focus and puts the pointer over its pixel (x, y).
    fn focus(&self, window: std::os::raw::c_ulong, x: i32, y: i32) {
        // SAFETY: plain requests on our display.
        unsafe {
            (self.xlib.XSetInputFocus)(self.display, window, x11_dl::xlib::RevertToParent, x11_dl::xlib::CurrentTime);
            (self.xtest.XTestFakeMotionEvent)(self.display, -1, x, y, 0);
            (self.xlib.XSync)(self.display, 0);
        }
    }

    /// Presses and releases the key named `name`.
    fn key(&self, name: &str) {
        let c = std::ffi::CString::new(name).expect("no NUL");
        // SAFETY: plain requests on our display.
        unsafe {
            let keycode = (self.xlib.XKeysymToKeycode)(self.display, (self.xlib.XStringToKeysym)(c.as_ptr()));
            assert_ne!(keycode, 0, "{name} has no keycode");
            (self.xtest.XTestFakeKeyEvent)(self.display, u32::from(keycode), 1, 0);
            (self.xtest.XTestFakeKeyEvent)(self.display, u32::from(keycode), 0, 0);
            (self.xlib.XSync)(self.display, 0);
        }
    }

    /// Drags with button 1 from (x0, y) to (x1, y) in steps.
    fn drag(&self, x0: i32, x1: i32, y: i32) {
        // SAFETY: plain requests on our display.
        unsafe {
            (self.xtest.XTestFakeMotionEvent)(self.display, -1, x0, y, 0);
            (self.xtest.XTestFakeButtonEvent)(self.display, 1, 1, 0);
            for k in 1..=4 {
                (self.xtest.XTestFakeMotionEvent)(self.display, -1, x0 + (x1 - x0) * k / 4, y, 0);
            }
            (self.xtest.XTestFakeButtonEvent)(self.display, 1, 0, 0);
            (self.xlib.XSync)(self.display, 0);
        }
    }
}

impl Drop for Typist {
    fn drop(&mut self) {
        // SAFETY: closing the display opened in `open`.
        unsafe { (self.xlib.XCloseDisplay)(self.display) };
    }
}

/// Waits up to 60 s for `path` (written whole: a temporary name, then renamed).
fn wait_for(path: &Path) -> Vec<u8> {
    let deadline = Instant::now() + Duration::from_secs(60);
    while !path.exists() {
        assert!(Instant::now() < deadline, "{} was never written", path.display());
        std::thread::sleep(Duration::from_millis(20));
    }
    pixels(path).2
}

#[test]
fn typed_keys_and_a_mouse_drag_reach_the_interactive_viewer() {
    let x = Xvfb::start();
    let dir = TempDir::new("typed");
    let viewer = Viewer(
        softgpu()
            .args(["view", "builtin:sv-zfail", "--size", SIZE, "--no-hud"])
            .current_dir(&dir.0)
            .env("DISPLAY", &x.display)
            .env_remove("WAYLAND_DISPLAY")
            .stderr(Stdio::null())
            .spawn()
            .expect("softgpu runs"),
    );
    let typist = Typist::open(&x.display);
    let window = typist.window("softgpu view builtin:sv-zfail");
    typist.focus(window, 160, 90);

    typist.key("p");
    let home = wait_for(&dir.0.join("softgpu-view-0000.png"));
    assert_eq!(differing_pixels(&home, &rendered(&dir.0, "sv-zfail")).len(), 0);

    typist.key("Tab");
    typist.key("p");
    let next = wait_for(&dir.0.join("softgpu-view-0001.png"));
    assert_eq!(differing_pixels(&next, &rendered(&dir.0, &next_sv_variant("sv-zfail"))).len(), 0, "typed Tab");

    typist.drag(100, 180, 90);
    typist.key("p");
    let dragged = wait_for(&dir.0.join("softgpu-view-0002.png"));
    assert!(differing_pixels(&dragged, &next).len() > 320 * 180 / 20, "the drag did not orbit");

    typist.key("Escape");
    let mut viewer = viewer;
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        if let Some(status) = viewer.0.try_wait().expect("wait") {
            break status;
        }
        assert!(Instant::now() < deadline, "Escape did not close the viewer");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status}");
}

#[test]
fn bad_view_options_are_clear_errors() {
    let no_display = |args: &[&str]| {
        let output = softgpu()
            .arg("view")
            .args(args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .expect("softgpu runs");
        assert_eq!(output.status.code(), Some(1), "{args:?}");
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    let stderr = no_display(&["builtin:sv-zfail", "--frames", "3"]);
    assert!(stderr.contains("--screenshot FILE and --frames N go together"), "{stderr}");
    let stderr = no_display(&["builtin:sv-zfail", "--screenshot", "a.jpg", "--frames", "3"]);
    assert!(stderr.contains("a.jpg: the screenshot must be a .png file"), "{stderr}");
    let stderr = no_display(&["builtin:sv-zfail", "--screenshot", "a.png", "--frames", "0"]);
    assert!(stderr.contains("--frames must be at least 1 (got 0)"), "{stderr}");
    let stderr = no_display(&["builtin:sv-zfail", "--screenshot", "a.png", "--frames", "1", "--keys", "Tab"]);
    assert!(stderr.contains("--frames must be at least 2"), "{stderr}");

    let x = Xvfb::start();
    let dir = TempDir::new("bad");
    let with_display = |args: &[&str]| {
        let output = softgpu()
            .arg("view")
            .args(args)
            .current_dir(&dir.0)
            .env("DISPLAY", &x.display)
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .expect("softgpu runs");
        assert_eq!(output.status.code(), Some(1), "{args:?}");
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    let stderr = with_display(&["builtin:no-such-scene", "--screenshot", "a.png", "--frames", "2"]);
    assert!(stderr.contains("unknown built-in scene 'no-such-scene'"), "{stderr}");
    let stderr = with_display(&["builtin:sv-zfail", "--screenshot", "a.png", "--frames", "2", "--keys", "NoSuchKey"]);
    assert!(stderr.contains("unknown key name 'NoSuchKey'"), "{stderr}");
    assert!(!dir.0.join("a.png").exists());
}
