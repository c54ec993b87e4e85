//! The viewer's window: an Xlib window (libX11 loaded at run time) that presents RGBA8 frames with
//! XPutImage, reads the presented pixels back from the X server with XGetImage, and turns X events
//! into [`Input`]s.

use std::ffi::{CStr, CString};
use std::os::raw::{c_int, c_long, c_uint, c_ulong};
use std::ptr;
use std::sync::atomic::{AtomicU8, Ordering};

use x11_dl::xlib;

/// What the user did, as the viewer's event handler sees it.
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// A key was pressed: its X keysym name ("Tab", "Left", "p", ...).
    Key(String),
    /// The pointer moved by (dx, dy) pixels with button 1 held.
    Drag(f32, f32),
    /// The mouse wheel turned: +1 away from the user, −1 towards.
    Wheel(f32),
    /// The window was asked to close.
    Close,
}

/// The last X protocol error code, recorded by [`record_error`] instead of Xlib's default handler
/// (which exits the process).
static LAST_ERROR: AtomicU8 = AtomicU8::new(0);

unsafe extern "C" fn record_error(_display: *mut xlib::Display, event: *mut xlib::XErrorEvent) -> c_int {
    if !event.is_null() {
        LAST_ERROR.store((*event).error_code, Ordering::SeqCst);
    }
    0
}

/// An open window of a fixed size.
pub struct Window {
    xlib: xlib::Xlib,
    display: *mut xlib::Display,
    window: c_ulong,
    gc: xlib::GC,
    visual: *mut xlib::Visual,
    depth: c_int,
    width: u32,
    height: u32,
    wm_delete: c_ulong,
    /// The 32-bit pixels XPutImage sends, in the visual's channel layout.
    pixels: Vec<u32>,
    masks: [c_ulong; 3],
    drag_from: Option<(i32, i32)>,
}

/// The bit shift of the lowest set bit of an 8-bit channel mask.
fn shift_of(mask: c_ulong) -> u32 {
    if mask == 0 {
        0
    } else {
        mask.trailing_zeros()
    }
}

impl Window {
    /// Opens `display_name`'s display and maps a `width`×`height` window titled `title`.
    pub fn open(display_name: &str, title: &str, width: u32, height: u32) -> Result<Window, String> {
        let xlib = xlib::Xlib::open().map_err(|e| format!("cannot load libX11 (Debian: libx11-6): {e}"))?;
        let name = CString::new(display_name).map_err(|_| "DISPLAY contains a NUL byte".to_string())?;
        // SAFETY: plain Xlib calls on the display this function opens; every pointer passed is
        // either returned by Xlib or points to live local data for the duration of the call.
        unsafe {
            (xlib.XSetErrorHandler)(Some(record_error));
            let display = (xlib.XOpenDisplay)(name.as_ptr());
            if display.is_null() {
                return Err(format!("cannot open display '{display_name}' (is an X server running there?)"));
            }
            let screen = (xlib.XDefaultScreen)(display);
            let visual = (xlib.XDefaultVisual)(display, screen);
            let depth = (xlib.XDefaultDepth)(display, screen);
            let masks = [(*visual).red_mask, (*visual).green_mask, (*visual).blue_mask];
            if depth < 24 || masks.iter().any(|m| m.count_ones() != 8) {
                (xlib.XCloseDisplay)(display);
                return Err(format!(
                    "display '{display_name}' has a {depth}-bit default visual; the viewer needs 24-bit TrueColor"
                ));
            }
            let root = (xlib.XRootWindow)(display, screen);
            let black = (xlib.XBlackPixel)(display, screen);
            let window = (xlib.XCreateSimpleWindow)(display, root, 0, 0, width, height, 0, black, black);
            let title_c = CString::new(title.replace('\0', " ")).unwrap_or_default();
            (xlib.XStoreName)(display, window, title_c.as_ptr());
            // A fixed size: frames are rendered at the requested size.
            let hints = (xlib.XAllocSizeHints)();
            if !hints.is_null() {
                (*hints).flags = xlib::PMinSize | xlib::PMaxSize;
                (*hints).min_width = width as c_int;
                (*hints).max_width = width as c_int;
                (*hints).min_height = height as c_int;
                (*hints).max_height = height as c_int;
                (xlib.XSetWMNormalHints)(display, window, hints);
                (xlib.XFree)(hints.cast());
            }
            let delete_name = CString::new("WM_DELETE_WINDOW").expect("no NUL");
            let mut wm_delete = (xlib.XInternAtom)(display, delete_name.as_ptr(), xlib::False);
            (xlib.XSetWMProtocols)(display, window, &mut wm_delete, 1);
            (xlib.XSelectInput)(
                display,
                window,
                xlib::KeyPressMask
                    | xlib::ButtonPressMask
                    | xlib::ButtonReleaseMask
                    | xlib::Button1MotionMask
                    | xlib::ExposureMask
                    | xlib::StructureNotifyMask,
            );
            (xlib.XMapWindow)(display, window);
            let gc = (xlib.XDefaultGC)(display, screen);
            let mut this = Window {
                xlib,
                display,
                window,
                gc,
                visual,
                depth,
                width,
                height,
                wm_delete,
                pixels: vec![0; (width * height) as usize],
                masks,
                drag_from: None,
            };
            this.wait_until_mapped()?;
            Ok(this)
        }
    }

    /// Blocks until the window is mapped (MapNotify), so that it can be drawn and read back.
    fn wait_until_mapped(&mut self) -> Result<(), String> {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        // SAFETY: reading events of our own display into a zeroed XEvent.
        unsafe {
            loop {
                while (self.xlib.XPending)(self.display) > 0 {
                    let mut event: xlib::XEvent = std::mem::zeroed();
                    (self.xlib.XNextEvent)(self.display, &mut event);
                    if event.get_type() == xlib::MapNotify {
                        return Ok(());
                    }
                }
                if std::time::Instant::now() > deadline {
                    return Err("the window was not mapped within 10 s".into());
                }
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        }
    }

    /// Draws `rgba` (8-bit RGBA, rows top-down, the window's size) into the window and waits
    /// until the X server has done it.
    pub fn present(&mut self, rgba: &[u8]) -> Result<(), String> {
        let [r, g, b] = self.masks.map(shift_of);
        for (dst, p) in self.pixels.iter_mut().zip(rgba.chunks_exact(4)) {
            *dst = (u32::from(p[0]) << r) | (u32::from(p[1]) << g) | (u32::from(p[2]) << b);
        }
        LAST_ERROR.store(0, Ordering::SeqCst);
        // SAFETY: the XImage borrows `self.pixels` (width·height 32-bit pixels) only during this
        // call; its data pointer is cleared before XDestroyImage so Xlib never frees our buffer.
        unsafe {
            let image = (self.xlib.XCreateImage)(
                self.display,
                self.visual,
                self.depth as c_uint,
                xlib::ZPixmap,
                0,
                self.pixels.as_mut_ptr().cast(),
                self.width,
                self.height,
                32,
                0,
            );
            if image.is_null() {
                return Err("XCreateImage failed".into());
            }
            (self.xlib.XPutImage)(self.display, self.window, self.gc, image, 0, 0, 0, 0, self.width, self.height);
            (*image).data = ptr::null_mut();
            (self.xlib.XDestroyImage)(image);
            (self.xlib.XSync)(self.display, xlib::False);
        }
        match LAST_ERROR.load(Ordering::SeqCst) {
            0 => Ok(()),
            code => Err(format!("X error {code} while presenting a frame")),
        }
    }

    /// The window's pixels as the X server holds them (XGetImage), as RGBA8 rows top-down with
    /// alpha 255.
    pub fn read_back(&mut self) -> Result<Vec<u8>, String> {
        LAST_ERROR.store(0, Ordering::SeqCst);
        // SAFETY: XGetImage returns an image we own and destroy; pixels are read with XGetPixel
        // within its bounds, or from its data rows for 32-bit pixels.
        unsafe {
            (self.xlib.XSync)(self.display, xlib::False);
            let image = (self.xlib.XGetImage)(
                self.display,
                self.window,
                0,
                0,
                self.width,
                self.height,
                !0 as c_ulong,
                xlib::ZPixmap,
            );
            if image.is_null() {
                let code = LAST_ERROR.load(Ordering::SeqCst);
                return Err(format!("XGetImage of the window failed (X error {code}); is it fully on screen?"));
            }
            let masks = [(*image).red_mask, (*image).green_mask, (*image).blue_mask];
            let shifts = masks.map(shift_of);
            let mut rgba = Vec::with_capacity((self.width * self.height * 4) as usize);
            for y in 0..self.height as c_int {
                for x in 0..self.width as c_int {
                    let pixel = (self.xlib.XGetPixel)(image, x, y);
                    for c in 0..3 {
                        rgba.push(((pixel & masks[c]) >> shifts[c]) as u8);
                    }
                    rgba.push(255);
                }
            }
            (self.xlib.XDestroyImage)(image);
            Ok(rgba)
        }
    }

    /// Sends a KeyPress of the key named `name` (an X keysym name) to this window through the X
    /// server, so that it arrives in [`Self::poll`] like a typed key.
    pub fn send_key(&mut self, name: &str) -> Result<(), String> {
        let keysym = keysym_of(&self.xlib, name).ok_or_else(|| format!("unknown key name '{name}'"))?;
        // SAFETY: XSendEvent of a fully initialised key event to our own window.
        unsafe {
            let keycode = (self.xlib.XKeysymToKeycode)(self.display, keysym);
            if keycode == 0 {
                return Err(format!("key '{name}' is not on this display's keyboard"));
            }
            let root = (self.xlib.XDefaultRootWindow)(self.display);
            let mut event: xlib::XEvent = std::mem::zeroed();
            event.key = xlib::XKeyEvent {
                type_: xlib::KeyPress,
                serial: 0,
                send_event: xlib::True,
                display: self.display,
                window: self.window,
                root,
                subwindow: 0,
                time: xlib::CurrentTime,
                x: 1,
                y: 1,
                x_root: 1,
                y_root: 1,
                state: 0,
                keycode: u32::from(keycode),
                same_screen: xlib::True,
            };
            (self.xlib.XSendEvent)(self.display, self.window, xlib::True, xlib::KeyPressMask as c_long, &mut event);
            (self.xlib.XSync)(self.display, xlib::False);
        }
        Ok(())
    }

    /// The inputs that arrived since the last call (without blocking).
    pub fn poll(&mut self) -> Vec<Input> {
        let mut inputs = Vec::new();
        // SAFETY: reading events of our own display; union fields are read by the event's type.
        unsafe {
            while (self.xlib.XPending)(self.display) > 0 {
                let mut event: xlib::XEvent = std::mem::zeroed();
                (self.xlib.XNextEvent)(self.display, &mut event);
                match event.get_type() {
                    xlib::KeyPress => {
                        let keysym = (self.xlib.XLookupKeysym)(&mut event.key, 0);
                        let name = (self.xlib.XKeysymToString)(keysym);
                        if !name.is_null() {
                            inputs.push(Input::Key(CStr::from_ptr(name).to_string_lossy().into_owned()));
                        }
                    }
                    xlib::ButtonPress => match event.button.button {
                        1 => self.drag_from = Some((event.button.x, event.button.y)),
                        4 => inputs.push(Input::Wheel(1.0)),
                        5 => inputs.push(Input::Wheel(-1.0)),
                        _ => {}
                    },
                    xlib::ButtonRelease if event.button.button == 1 => self.drag_from = None,
                    xlib::MotionNotify => {
                        let (x, y) = (event.motion.x, event.motion.y);
                        if let Some((x0, y0)) = self.drag_from.replace((x, y)) {
                            inputs.push(Input::Drag((x - x0) as f32, (y - y0) as f32));
                        }
                    }
                    xlib::ClientMessage if event.client_message.data.get_long(0) as c_ulong == self.wm_delete => {
                        inputs.push(Input::Close)
                    }
                    _ => {}
                }
            }
        }
        inputs
    }
}

/// The keysym named `name` ("Tab", "Left", "p", "F12"), or `None`.
fn keysym_of(xlib: &xlib::Xlib, name: &str) -> Option<c_ulong> {
    let c = CString::new(name).ok()?;
    // SAFETY: XStringToKeysym reads a NUL-terminated string.
    let keysym = unsafe { (xlib.XStringToKeysym)(c.as_ptr()) };
    (keysym != 0).then_some(keysym)
}

impl Drop for Window {
    fn drop(&mut self) {
        // SAFETY: the display and window were created by `open` and are released once here.
        unsafe {
            (self.xlib.XDestroyWindow)(self.display, self.window);
            (self.xlib.XCloseDisplay)(self.display);
        }
    }
}
