//! A table of broken inputs run through `softgpu render`: each must exit 1 with `error: FILE:LINE:COLUMN: ...`
//! quoting the bad value, print nothing on stdout and write no output file (never a panic or a signal).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn assets() -> PathBuf {
    let dir = std::env::var("SOFTGPU_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|_| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/assets")));
    assert!(
        dir.join("Box/glTF-Binary/Box.glb").exists(),
        "the shared assets are needed: {} (or set SOFTGPU_ASSETS)",
        dir.display()
    );
    dir
}

fn fresh_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("softgpu-bad-input-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> =
        walk(dir).into_iter().map(|p| p.strip_prefix(dir).unwrap().display().to_string()).collect();
    names.sort();
    names
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(walk(&path));
        }
        out.push(path);
    }
    out
}

/// 1-based line and column (in characters) of byte `offset` of `text`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// Where the error must point.
enum At {
    /// No position: the message names this file (relative to the row's directory).
    File(&'static str),
    /// A command-line value with no file to name.
    Flag,
    /// In scene file `file`, at the first occurrence of `token`.
    Token { file: &'static str, token: &'static str },
    /// In scene file `file`, at its end (where a closing bracket was expected).
    End { file: &'static str },
}

struct Row {
    name: &'static str,
    /// Files written into the row's directory: (relative name, contents).
    files: Vec<(String, Vec<u8>)>,
    /// The command's arguments; `{dir}` is replaced by the row's directory.
    args: Vec<&'static str>,
    at: At,
    /// Every one of these must appear in the message (after `error: FILE:LINE:COLUMN: `); `{dir}` is replaced.
    all_of: Vec<&'static str>,
    /// At least one of these must appear in the message (empty: no requirement).
    any_of: Vec<&'static str>,
    /// A memory cap for the process in KiB (`ulimit -v`), and a time it must finish within.
    limits: Option<(u64, Duration)>,
}

fn scene(name: &'static str, text: &str, at: At, all_of: Vec<&'static str>) -> Row {
    Row {
        name,
        files: vec![("scene.toml".into(), text.as_bytes().to_vec())],
        args: vec!["render", "{dir}/scene.toml", "-o", "{dir}/out.png"],
        at,
        all_of,
        any_of: vec![],
        limits: None,
    }
}

fn token(token: &'static str) -> At {
    At::Token { file: "scene.toml", token }
}

/// A minimal scene that loads and renders.
const VALID: &str = "[output]\nsize = [32, 18]\n\n[[objects]]\nmesh.cube = {}\n";

/// A point light and a height field for the bump materials' rows.
const BUMP_BASE: &str =
    "[[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\n\n[textures.h]\nbricks_height = { size = 16 }\n\n";

/// A light with volume shadows and an open plane that casts them unless the file says otherwise.
const OPEN_CASTER: &str = r#"[output]
size = [64, 36]

[[lights]]
name = "sun"
type = "point"
position = [0.0, 5.0, 0.0]
shadow = "volume"

[[objects]]
name = "ground"
mesh.plane = { size = [4.0, 4.0], segments = 2 }
"#;

/// A spot light with a shadow map, its options table open for one more key.
const SPOT_MAP: &str = "[[lights]]\ntype = \"spot\"\nposition = [0.0, 5.0, 0.0]\ndirection = [0.0, -1.0, 0.0]\n\
    shadow = \"map\"\n\n[lights.shadow_map]\n";

/// A projector of the texture "slide" with `fov` (a `fov = ...` line), then the texture.
fn projector(fov: &str) -> String {
    format!(
        "[[projectors]]\nposition = [0.0, 3.0, 3.0]\ntarget = [0.0, 0.0, 0.0]\n{fov}\ntexture = \"slide\"\n\n\
         [textures.slide]\nchecker = {{ size = 8, squares = 2 }}\n"
    )
}

/// A PNG signature and an IHDR chunk (with a correct CRC) claiming `width`×`height` RGBA8, then a
/// tiny IDAT and IEND: decoding it for real would need width × height × 4 bytes.
fn png_header_only(width: u32, height: u32) -> Vec<u8> {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &b in bytes {
            crc ^= b as u32;
            for _ in 0..8 {
                crc = if crc & 1 != 0 { (crc >> 1) ^ 0xEDB8_8320 } else { crc >> 1 };
            }
        }
        !crc
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend(data);
        out.extend(&body);
        out.extend(crc32(&body).to_be_bytes());
    }
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend(width.to_be_bytes());
    ihdr.extend(height.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]); // 8-bit RGBA, deflate, no filter, no interlace
    chunk(&mut png, b"IHDR", &ihdr);
    // A stored (uncompressed) zlib stream of 16 zero bytes: a valid but far too short image.
    let mut idat = vec![0x78, 0x01, 0x01, 16, 0, !16, 0xff];
    idat.extend([0u8; 16]);
    idat.extend(0x0010_0001u32.to_be_bytes()); // adler32 of 16 zero bytes
    chunk(&mut png, b"IDAT", &idat);
    chunk(&mut png, b"IEND", &[]);
    png
}

fn rows() -> Vec<Row> {
    let assets = assets();
    let glb = std::fs::read(assets.join("Box/glTF-Binary/Box.glb")).unwrap();
    let trunc = glb[..glb.len() / 2].to_vec();
    let half_len: &'static str = Box::leak(format!("{}", trunc.len()).into_boxed_str());
    let tc = assets.join("TextureCoordinateTest/glTF");
    let gltf_files: Vec<(String, Vec<u8>)> = ["TextureCoordinateTest.gltf", "TextureCoordinateTest.bin"]
        .iter()
        .map(|f| (f.to_string(), std::fs::read(tc.join(f)).unwrap()))
        .chain(std::iter::once((
            "TextureCoordinateTemplate.png".to_string(),
            b"this is not a PNG file at all, just some garbage bytes".repeat(20),
        )))
        .collect();
    assert!(tc.join("TextureCoordinateTemplate.png").exists(), "the glTF's image is TextureCoordinateTemplate.png");
    let with_valid = |mut row: Row| {
        row.files = vec![("scene.toml".into(), VALID.as_bytes().to_vec())];
        row
    };
    let open_caster = |extra: &str| format!("{OPEN_CASTER}{extra}");
    vec![
        // TOML syntax.
        scene("unclosed bracket at the end", "[output]\nsize = [320, 180\n", At::End { file: "scene.toml" }, vec!["]"]),
        scene(
            "unclosed bracket before the next key",
            "[output]\nsize = [320, 180\nbackground = [0.0, 0.0, 0.0, 1.0]\n",
            token("background"),
            vec!["]", "background"],
        ),
        // Types.
        scene("size is a string", "[output]\nsize = \"big\"\n", token("\"big\""), vec!["big"]),
        scene("fov_y is a string", "[camera]\nfov_y = \"wide\"\n", token("\"wide\""), vec!["wide"]),
        // Unknown keys.
        scene("unknown table [outptu]", "[outptu]\nsize = [10, 10]\n", token("outptu"), vec!["outptu"]),
        scene("misspelt camera key", "[camera]\npositon = [0.0, 1.0, 2.0]\n", token("positon"), vec!["positon"]),
        scene("unused mesh parameter", "[[objects]]\nmesh.cube = { radius = 1.0 }\n", token("radius"), vec!["radius"]),
        // Missing files.
        scene(
            "missing image file",
            "[textures.t]\nfile = \"nope.png\"\n",
            token("\"nope.png\""),
            vec!["{dir}/nope.png"],
        ),
        scene("missing model file", "[[objects]]\nmesh.file = \"nope.glb\"\n", token("\"nope.glb\""), vec!["{dir}/nope.glb"]),
        Row {
            files: vec![],
            args: vec!["render", "{dir}/no-such-scene.toml", "-o", "{dir}/out.png"],
            ..scene("missing scene file", "", At::File("no-such-scene.toml"), vec!["{dir}/no-such-scene.toml"])
        },
        // An open mesh cannot cast a volume shadow.
        scene("open plane casts a volume shadow", &open_caster(""), token("[[objects]]"), vec!["ground"]),
        // Output size.
        scene("output size 100000x100000", "[output]\nsize = [100000, 100000]\n", token("[100000"), vec!["100000"]),
        Row {
            any_of: vec!["width 0", "[0, 10]", "0x10"],
            ..scene("output size 0x10", "[output]\nsize = [0, 10]\n", token("[0, 10]"), vec![])
        },
        Row {
            files: vec![],
            args: vec!["render", "builtin:raster-smoke", "-o", "{dir}/out.png", "--size", "100000x100000"],
            ..scene("--size 100000x100000", "", At::Flag, vec!["100000x100000"])
        },
        // Transforms.
        scene(
            "NaN translate",
            "[[objects]]\nmesh.cube = {}\ntranslate = [nan, 0.0, 0.0]\n",
            token("[nan"),
            vec!["translate", "nan"],
        ),
        scene("zero scale", "[[objects]]\nmesh.cube = {}\nscale = 0.0\n", token("0.0\n"), vec!["scale", "0.0"]),
        scene("infinite rotate", "[[objects]]\nmesh.cube = {}\nrotate = [inf, 0, 0]\n", token("[inf"), vec!["rotate", "inf"]),
        // Broken models and images.
        Row {
            files: vec![("trunc.glb".into(), trunc.clone())],
            args: vec!["render", "{dir}/trunc.glb", "-o", "{dir}/out.png"],
            ..scene("truncated .glb rendered directly", "", At::File("trunc.glb"), vec!["{dir}/trunc.glb", half_len])
        },
        {
            let mut row = scene(
                "truncated .glb in a scene",
                "[[objects]]\nmesh.file = \"trunc.glb\"\n",
                token("\"trunc.glb\""),
                vec!["{dir}/trunc.glb", half_len],
            );
            row.files.push(("trunc.glb".into(), trunc));
            row
        },
        Row {
            files: gltf_files.clone(),
            args: vec!["render", "{dir}/TextureCoordinateTest.gltf", "-o", "{dir}/out.png"],
            ..scene(
                "glTF image that is not a PNG",
                "",
                At::File("TextureCoordinateTest.gltf"),
                vec!["{dir}/TextureCoordinateTest.gltf", "TextureCoordinateTemplate.png"],
            )
        },
        {
            let mut row = scene(
                "glTF with a garbage PNG in a scene",
                "[[objects]]\nmesh.file = \"TextureCoordinateTest.gltf\"\n",
                token("\"TextureCoordinateTest.gltf\""),
                vec!["TextureCoordinateTemplate.png"],
            );
            row.files.extend(gltf_files);
            row
        },
        {
            let mut row = scene(
                "PNG header claiming 100000x100000",
                "[textures.t]\nfile = \"huge.png\"\n",
                token("\"huge.png\""),
                vec!["{dir}/huge.png"],
            );
            row.any_of = vec!["100000x100000", "100000 x 100000", "100000×100000"];
            row.files.push(("huge.png".into(), png_header_only(100_000, 100_000)));
            // 1 GiB of address space: the 40 GB the header asks for cannot be had.
            row.limits = Some((1 << 20, Duration::from_secs(1)));
            row
        },
        // References to unknown names.
        scene("unknown material", "[[objects]]\nmesh.cube = {}\nmaterial = \"nope\"\n", token("\"nope\""), vec!["nope"]),
        scene(
            "pass draws an unknown object",
            "[[objects]]\nname = \"box\"\nmesh.cube = {}\n\n[[passes]]\nname = \"p\"\nobjects = [\"nope\"]\n",
            token("\"nope\""),
            vec!["nope"],
        ),
        scene(
            "material uses an unknown texture",
            "[materials.m]\nunlit = { texture = { name = \"nope\" } }\n",
            token("\"nope\""),
            vec!["nope"],
        ),
        // Techniques that lack what they need.
        scene(
            "reflect material without [environment]",
            "[materials.chrome]\nreflect = { reflectivity = 0.5 }\n\n[[objects]]\nmesh.cube = {}\nmaterial = \"chrome\"\n",
            token("[materials.chrome]"),
            vec!["chrome", "environment"],
        ),
        // Shadow maps, volume methods and projectors.
        scene(
            "unknown shadow map filter",
            &format!("{SPOT_MAP}filter = \"bilinear\"\n"),
            token("\"bilinear\""),
            vec!["bilinear", "hardware_2x2"],
        ),
        scene("shadow map size 0", &format!("{SPOT_MAP}size = 0\n"), token("0\n"), vec!["size 0", "1..=8192"]),
        scene("shadow map size 10000", &format!("{SPOT_MAP}size = 10000\n"), token("10000"), vec!["10000", "1..=8192"]),
        scene(
            "point light cube map size 4096",
            "[[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\nshadow = \"map\"\n\n[lights.shadow_map]\nsize = 4096\n",
            token("4096"),
            vec!["4096", "1..=2048"],
        ),
        scene("NaN shadow bias", &format!("{SPOT_MAP}bias = {{ slope = nan }}\n"), token("nan"), vec!["slope", "nan"]),
        scene("unknown shadow form", &format!("{SPOT_MAP}form = \"modulate\"\n"), token("\"modulate\""), vec!["modulate", "gated"]),
        scene("pcf kernel 0", &format!("{SPOT_MAP}filter = {{ pcf = 0 }}\n"), token("{ pcf"), vec!["pcf kernel 0"]),
        scene(
            "williams form with pcf",
            &format!("{SPOT_MAP}filter = {{ pcf = 4 }}\nform = \"williams\"\n"),
            token("\"williams\""),
            vec!["\"williams\"", "gated"],
        ),
        scene(
            "pcss on a directional light",
            "[[lights]]\ntype = \"directional\"\ndirection = [0.0, -1.0, 0.0]\nshadow = \"map\"\n\n[lights.shadow_map]\nfilter = \"pcss\"\n",
            token("\"pcss\""),
            vec!["pcss", "spot"],
        ),
        scene(
            "shadow_map options without shadow = map",
            "[[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\n\n[lights.shadow_map]\nsize = 512\n",
            token("[lights.shadow_map]"),
            vec!["shadow = \"map\""],
        ),
        scene(
            "unknown volume count",
            "[[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\nshadow = \"volume\"\n\n[lights.shadow_volume]\ncount = \"odd\"\n",
            token("\"odd\""),
            vec!["odd", "parity"],
        ),
        scene("projector with zero fov", &projector("fov = 0.0"), token("0.0\ntexture"), vec!["fov", "0"]),
        scene("projector with an unknown slide", &projector("fov = 30.0").replace("\"slide\"", "\"slides\""), token("\"slides\""), vec!["slides", "slide"]),
        scene("projector looking at itself", &projector("fov = 30.0").replace("target = [0.0, 0.0, 0.0]", "target = [0.0, 3.0, 3.0]"), token("[[projectors]]"), vec!["no view"]),
        scene(
            "volume shadows with stencil = 0",
            "[output]\nstencil = 0\n\n[[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\nshadow = \"volume\"\n",
            token("\"volume\""),
            vec!["stencil"],
        ),
        // The step-4 material techniques.
        scene(
            "bump space that does not exist",
            &format!("{BUMP_BASE}[materials.m]\nbump = {{ normal_map = {{ name = \"h\" }}, space = \"clip\" }}\n"),
            token("\"clip\""),
            vec!["clip", "tangent", "eye", "world"],
        ),
        scene(
            "eye-space bump without a local viewer",
            &format!(
                "{BUMP_BASE}[materials.m]\nbump = {{ normal_map = {{ name = \"h\" }}, space = \"eye\", local_viewer = false }}\n"
            ),
            token("\"eye\""),
            vec!["'m'", "eye", "local_viewer"],
        ),
        scene(
            "blinn_phong frequency that does not exist",
            &format!("{BUMP_BASE}[materials.m]\nblinn_phong = {{ frequency = \"per_pixel\" }}\n"),
            token("\"per_pixel\""),
            vec!["per_pixel", "per_vertex", "per_fragment"],
        ),
        scene(
            "blinn_phong shininess out of range",
            &format!("{BUMP_BASE}[materials.m]\nblinn_phong = {{ shininess = 500.0 }}\n"),
            token("500.0"),
            vec!["shininess", "500"],
        ),
        scene(
            "emboss with an unknown height texture",
            &format!("{BUMP_BASE}[materials.m]\nemboss = {{ height = {{ name = \"nope\" }} }}\n"),
            token("\"nope\""),
            vec!["nope", "h"],
        ),
        scene(
            "derivative_map bump_height nan",
            &format!("{BUMP_BASE}[materials.m]\nderivative_map = {{ height = {{ name = \"h\" }}, bump_height = nan }}\n"),
            token("nan"),
            vec!["bump_height", "nan"],
        ),
        scene(
            "normal_index without a light",
            "[textures.h]\nbricks_height = { size = 16 }\n\n[materials.m]\nnormal_index = { height = { name = \"h\" } }\n",
            token("[materials.m]"),
            vec!["'m'", "light"],
        ),
        scene(
            "reflective_bump without [environment]",
            &format!("{BUMP_BASE}[materials.m]\nreflective_bump = {{ normal_map = {{ name = \"h\" }} }}\n"),
            token("[materials.m]"),
            vec!["'m'", "environment"],
        ),
        scene(
            "reflective_bump program with a dynamic environment",
            &format!(
                "{BUMP_BASE}[environment]\ndynamic = {{ position = [0.0, 0.0, 0.0], size = 8 }}\n\n[materials.m]\n\
                 reflective_bump = {{ normal_map = {{ name = \"h\" }} }}\n"
            ),
            token("[materials.m]"),
            vec!["'m'", "dynamic", "texture_shader"],
        ),
        scene(
            "emboss lit only by a volume-shadowed light",
            "[[lights]]\ntype = \"point\"\nposition = [0.0, 5.0, 0.0]\nshadow = \"volume\"\n\n\
             [textures.h]\nbricks_height = { size = 16 }\n\n[materials.m]\nemboss = { height = { name = \"h\" } }\n",
            token("[materials.m]"),
            vec!["'m'", "volume"],
        ),
        scene(
            "reflective_bump texture_shader on a sphere",
            &format!(
                "{BUMP_BASE}[environment]\ndynamic = {{ position = [0.0, 0.0, 0.0], size = 8 }}\n\n[materials.m]\n\
                 reflective_bump = {{ normal_map = {{ name = \"h\" }}, form = \"texture_shader\" }}\n\n\
                 [[objects]]\nname = \"ball\"\nmesh.sphere = {{}}\nmaterial = \"m\"\n"
            ),
            token("\"texture_shader\""),
            vec!["ball", "plane", "program"],
        ),
        // Shade-first materials.
        scene(
            "shade_first on a sphere",
            &format!(
                "{BUMP_BASE}[materials.sf]\nshade_first = {{}}\n\n[[objects]]\nname = \"ball\"\nmesh.sphere = {{}}\nmaterial = \"sf\"\n"
            ),
            token("\"sf\"\n"),
            vec!["ball", "'sf'", "torus", "sphere"],
        ),
        scene(
            "shade_first texture_size 0",
            &format!("{BUMP_BASE}[materials.sf]\nshade_first = {{ texture_size = [0, 256] }}\n"),
            token("[0, 256]"),
            vec!["'sf'", "texture_size", "0x256", "4096"],
        ),
        scene(
            "shade_first texture_size above 4096",
            &format!("{BUMP_BASE}[materials.sf]\nshade_first = {{ texture_size = [1024, 8192] }}\n"),
            token("[1024, 8192]"),
            vec!["texture_size", "1024x8192", "4096"],
        ),
        scene(
            "shade_first max_edge_pixels nan",
            &format!("{BUMP_BASE}[materials.sf]\nshade_first = {{ max_edge_pixels = nan }}\n"),
            token("nan"),
            vec!["max_edge_pixels", "NaN"],
        ),
        scene(
            "shade_first max_edge_pixels 0",
            &format!("{BUMP_BASE}[materials.sf]\nshade_first = {{ max_edge_pixels = 0.0 }}\n"),
            token("0.0 }"),
            vec!["max_edge_pixels", "got 0"],
        ),
        scene(
            "shade_first lit by a directional light",
            "[[lights]]\ntype = \"directional\"\ndirection = [0.0, -1.0, 0.0]\n\n[materials.sf]\nshade_first = {}\n",
            token("[materials.sf]"),
            vec!["'sf'", "first light", "point"],
        ),
        // Command-line values.
        with_valid(Row {
            args: vec!["render", "{dir}/scene.toml", "--frames", "0", "-o", "{dir}/f_%04d.png"],
            ..scene("--frames 0", "", At::Flag, vec!["--frames", "0"])
        }),
        with_valid(Row {
            args: vec!["render", "{dir}/scene.toml", "--frames", "3", "-o", "{dir}/out.png"],
            ..scene("--frames 3 without a %04d pattern", "", At::File("out.png"), vec!["{dir}/out.png", "%"])
        }),
        with_valid(Row {
            args: vec!["render", "{dir}/scene.toml", "-o", "{dir}/out.jpg"],
            ..scene("output .jpg", "", At::File("out.jpg"), vec!["{dir}/out.jpg"])
        }),
    ]
}

fn softgpu(args: &[String], limits: Option<(u64, Duration)>) -> Output {
    let mut command = match limits {
        Some((kib, _)) => {
            let mut c = Command::new("sh");
            c.arg("-c").arg(format!("ulimit -v {kib} && exec \"$0\" \"$@\"")).arg(env!("CARGO_BIN_EXE_softgpu"));
            c
        }
        None => Command::new(env!("CARGO_BIN_EXE_softgpu")),
    };
    command.args(args).output().unwrap()
}

/// Runs `row`; returns what is wrong with the outcome, if anything.
fn check(row: &Row) -> Result<(), String> {
    let dir = fresh_dir(&row.name.replace(|c: char| !c.is_ascii_alphanumeric(), "_"));
    let d = dir.display().to_string();
    for (name, bytes) in &row.files {
        std::fs::write(dir.join(name), bytes).unwrap();
    }
    let before = listing(&dir);
    let args: Vec<String> = row.args.iter().map(|a| a.replace("{dir}", &d)).collect();
    let start = Instant::now();
    let out = softgpu(&args, row.limits);
    let elapsed = start.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let mut problems = Vec::new();
    match out.status.code() {
        Some(1) => {}
        Some(101) => problems.push("exit 101: a panic".to_string()),
        Some(c) => problems.push(format!("exit status {c}, not 1")),
        None => problems.push(format!("killed by a signal ({:?})", out.status)),
    }
    if !out.stdout.is_empty() {
        problems.push(format!("stdout not empty: {:?}", String::from_utf8_lossy(&out.stdout)));
    }
    let message = match &row.at {
        At::File(file) => {
            let named = format!("{d}/{file}");
            if !stderr.contains(&named) {
                problems.push(format!("does not name {named}"));
            }
            stderr.strip_prefix("error: ").map(str::to_string)
        }
        At::Flag => stderr.strip_prefix("error: ").map(str::to_string),
        At::Token { file, .. } | At::End { file } => {
            let text = String::from_utf8(row.files.iter().find(|(n, _)| n == file).unwrap().1.clone()).unwrap();
            let offset = match row.at {
                At::Token { token, .. } => {
                    text.find(token).unwrap_or_else(|| panic!("{}: no {token:?} in the input", row.name))
                }
                _ => text.len(),
            };
            let (line, column) = line_col(&text, offset);
            let prefix = format!("error: {d}/{file}:{line}:{column}: ");
            let message = stderr.strip_prefix(prefix.as_str()).map(str::to_string);
            if message.is_none() {
                problems.push(format!("stderr does not start with `{prefix}`"));
            }
            message
        }
    };
    if !stderr.starts_with("error: ") {
        problems.push("stderr does not start with `error: `".into());
    }
    let message = message.unwrap_or_default();
    for needle in &row.all_of {
        let needle = needle.replace("{dir}", &d);
        if !message.contains(&needle) {
            problems.push(format!("the message lacks `{needle}`"));
        }
    }
    if !row.any_of.is_empty() && !row.any_of.iter().any(|n| message.contains(n)) {
        problems.push(format!("the message has none of {:?}", row.any_of));
    }
    if let Some((_, time)) = row.limits {
        if elapsed > time {
            problems.push(format!("took {elapsed:?}, more than {time:?}"));
        }
    }
    let after = listing(&dir);
    if after != before {
        problems.push(format!(
            "files were created: {:?}",
            after.iter().filter(|f| !before.contains(f)).collect::<Vec<_>>()
        ));
    }
    let _ = std::fs::remove_dir_all(&dir);
    if problems.is_empty() {
        eprintln!("ok    {}: {}", row.name, stderr.trim_end().replace('\n', " | "));
        Ok(())
    } else {
        Err(format!("{}: {}\n    args: {:?}\n    stderr: {}", row.name, problems.join("; "), args, stderr.trim_end()))
    }
}

/// Every row of the table fails the way the contract says; all failures are reported together.
#[test]
fn broken_inputs_exit_1_naming_the_file_position_and_value() {
    let rows = rows();
    assert!(rows.len() >= 30, "the table has its rows");
    let failures: Vec<String> = rows.iter().filter_map(|row| check(row).err()).collect();
    assert!(failures.is_empty(), "{} of {} rows failed:\n{}", failures.len(), rows.len(), failures.join("\n"));
}

fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG", "{} is a PNG", path.display());
    (u32::from_be_bytes(bytes[16..20].try_into().unwrap()), u32::from_be_bytes(bytes[20..24].try_into().unwrap()))
}

/// The open plane that is refused as a volume caster renders once it either counts its open edges
/// as silhouettes or casts no shadow.
#[test]
fn open_caster_renders_with_silhouette_edges_or_without_casting() {
    for (name, extra) in [("silhouette", "open_edges = \"silhouette\"\n"), ("no_cast", "cast_shadows = false\n")] {
        let dir = fresh_dir(name);
        let scene = dir.join("scene.toml");
        std::fs::write(&scene, format!("{OPEN_CASTER}{extra}")).unwrap();
        let out_png = dir.join("out.png");
        let args: Vec<String> = ["render", scene.to_str().unwrap(), "-o", out_png.to_str().unwrap()]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let out = softgpu(&args, None);
        assert_eq!(out.status.code(), Some(0), "{extra}: {}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(png_size(&out_png), (64, 36), "{extra}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// The table's inputs are broken only where intended: the valid scene they build on renders.
#[test]
fn the_valid_scene_the_table_builds_on_renders() {
    let dir = fresh_dir("valid");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, VALID).unwrap();
    let out_png = dir.join("out.png");
    let args: Vec<String> =
        ["render", scene.to_str().unwrap(), "-o", out_png.to_str().unwrap()].iter().map(|s| s.to_string()).collect();
    let out = softgpu(&args, None);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(png_size(&out_png), (32, 18));
    let _ = std::fs::remove_dir_all(&dir);
}
