//! glTF 2.0 import: meshes, node transforms, materials and their textures, cameras and lights.
//!
//! [`load`] reads a `.gltf` (with its external or `data:` buffers and images) or a `.glb` and
//! flattens the default scene (or the first scene) into world-placed primitives, materials,
//! decoded textures, cameras and KHR_lights_punctual lights.
//!
//! Conventions:
//! * **Texture coordinates.** glTF's UV origin is the top-left of the image (v = 0 is the first
//!   row of the file). softgpu's row 0 is at t = 0, so images are uploaded **with their rows
//!   flipped** (the file's last row becomes softgpu row 0). A glTF coordinate (u, v) therefore
//!   samples the intended texel at softgpu (s, t) = (u, 1 − v); [`ImportedPrimitive::texcoords0`]
//!   and `texcoords1` keep the file's (u, v) and [`gl_texcoord`] converts.
//! * **Colour spaces.** Images used as base colour or emissive become `Srgb8Alpha8` (decoded to
//!   linear when stored); every other image is `Rgba8` (linear). An image used both ways is
//!   decoded once, as sRGB. Normal maps get renormalized mipmaps.
//! * **Samplers.** glTF REPEAT / CLAMP_TO_EDGE / MIRRORED_REPEAT map to the softgpu wrap modes of
//!   the same name; an absent filter is LINEAR_MIPMAP_LINEAR (min) / LINEAR (mag). Mipmaps are
//!   generated for an image when any sampler using it has a mipmap filter.
//! * **Tangents.** A primitive with TEXCOORD_0 but no TANGENT gets MikkTSpace tangents (on
//!   the flat normals if NORMAL is absent too), flagged by
//!   [`ImportedPrimitive::tangents_generated`]; supplied tangents are kept as they are.
//! * **Not handled:** KHR_texture_transform, morph targets and skins (ignored), instancing,
//!   16-bit channels (reduced to 8 bits), primitives of points and lines (an error).
//! * **Winding.** glTF front faces are counter-clockwise. A node whose world matrix has a
//!   negative determinant mirrors the geometry; [`ImportedPrimitive::flips_winding`] reports it
//!   and [`ImportedPrimitive::to_world_triangles`] reverses each triangle so CCW stays front.

use std::io::Cursor;
use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec3};
use softgpu::{MagFilter, MinFilter, SamplerState, Texture, TextureFormat, WrapMode};

/// Largest image side accepted (softgpu's MAX_TEXTURE_SIZE); checked from the header before any
/// texel is allocated.
pub const MAX_IMAGE_SIZE: u32 = 16384;

/// What went wrong importing a glTF file. Every variant names the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A `.glb` shorter than its header says (or shorter than a header).
    #[error("{path}: truncated .glb: {detail}")]
    TruncatedGlb { path: PathBuf, detail: String },
    /// The JSON or binary container is invalid.
    #[error("{path}: invalid glTF: {detail}")]
    Invalid { path: PathBuf, detail: String },
    /// A buffer's external file does not exist or cannot be read.
    #[error("{path}: buffer {index} ({uri}): cannot read {tried}: {detail}")]
    MissingBuffer { path: PathBuf, index: usize, uri: String, tried: PathBuf, detail: String },
    /// A buffer is shorter than its byteLength, or a data URI is malformed.
    #[error("{path}: buffer {index}: {detail}")]
    BadBuffer { path: PathBuf, index: usize, detail: String },
    /// An image's external file does not exist or cannot be read.
    #[error("{path}: image {index} ({uri}): cannot read {tried}: {detail}")]
    MissingImage { path: PathBuf, index: usize, uri: String, tried: PathBuf, detail: String },
    /// An image is not the format it claims, is corrupt, or claims absurd dimensions.
    #[error("{path}: image {index} ({name}): {detail}")]
    BadImage { path: PathBuf, index: usize, name: String, detail: String },
    /// A primitive the importer cannot turn into triangles, or with missing/invalid attributes.
    #[error("{path}: mesh {mesh} ({name}) primitive {primitive}: {detail}")]
    BadPrimitive { path: PathBuf, mesh: usize, name: String, primitive: usize, detail: String },
}

/// A texture reference of a material: which decoded image, which TEXCOORD set and how to sample.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`ImportedScene::images`].
    pub image: usize,
    /// TEXCOORD_n set.
    pub texcoord: u32,
    /// The glTF sampler mapped to softgpu (default: REPEAT, LINEAR_MIPMAP_LINEAR / LINEAR).
    pub sampler: SamplerState,
}

/// glTF alpha modes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    /// Alpha ignored.
    Opaque,
    /// Alpha test against the cutoff (default 0.5).
    Mask { cutoff: f32 },
    /// Alpha blending.
    Blend,
}

/// A metallic-roughness material.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedMaterial {
    pub name: Option<String>,
    /// Linear RGBA factor.
    pub base_color_factor: [f32; 4],
    /// Base colour texture (sRGB).
    pub base_color: Option<TextureRef>,
    pub metallic_factor: f32,
    pub roughness_factor: f32,
    /// Metallic (B) and roughness (G) texture (linear).
    pub metallic_roughness: Option<TextureRef>,
    /// Tangent-space normal map (linear, OpenGL +Y convention).
    pub normal: Option<TextureRef>,
    pub normal_scale: f32,
    /// Occlusion (R, linear).
    pub occlusion: Option<TextureRef>,
    pub occlusion_strength: f32,
    /// Emissive texture (sRGB).
    pub emissive: Option<TextureRef>,
    /// Linear emissive factor, multiplied by KHR_materials_emissive_strength when present.
    pub emissive_factor: [f32; 3],
    pub double_sided: bool,
    pub alpha_mode: AlphaMode,
}

/// One primitive placed by its node: vertex data in object space plus the world matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedPrimitive {
    /// `node/mesh#primitive` (names from the file, or "node"/"mesh").
    pub name: String,
    /// Product of the node transforms from the scene root.
    pub world_from_object: Mat4,
    pub positions: Vec<[f32; 3]>,
    /// Supplied normals, or flat face normals (then the vertices are unwelded per triangle).
    pub normals: Vec<[f32; 3]>,
    /// Tangents (xyz, w = bitangent sign): the file's TANGENT untouched, or, when it has none but
    /// has TEXCOORD_0, MikkTSpace tangents (see [`Self::tangents_generated`]); `None` without
    /// TEXCOORD_0.
    pub tangents: Option<Vec<[f32; 4]>>,
    /// `tangents` were generated here with MikkTSpace (the file has no TANGENT). They are
    /// computed on softgpu's texcoords (u, 1 − v) (see [`gl_texcoord`]), as glTF prescribes: the
    /// tangent points along +∂P/∂u and the bitangent `w · (N × T)` along −∂P/∂v, i.e. up the image,
    /// the +Y of glTF's normal maps.
    pub tangents_generated: bool,
    /// TEXCOORD_0 as in the file (u, v), top-left origin; see [`gl_texcoord`].
    pub texcoords0: Option<Vec<[f32; 2]>>,
    /// TEXCOORD_1 as in the file.
    pub texcoords1: Option<Vec<[f32; 2]>>,
    /// COLOR_0 as linear RGBA.
    pub colors: Option<Vec<[f32; 4]>>,
    /// Triangle list (strips and fans converted), CCW front in object space.
    pub indices: Vec<u32>,
    /// Index into [`ImportedScene::materials`]; `None`: the glTF default material.
    pub material: Option<usize>,
    /// det(world_from_object) < 0: the world-space winding is reversed by the transform.
    pub flips_winding: bool,
}

/// A primitive in world space, ready to draw without a model matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldTriangles {
    pub positions: Vec<[f32; 3]>,
    /// Transformed by the inverse transpose and renormalized.
    pub normals: Vec<[f32; 3]>,
    /// xyz transformed by the linear part and renormalized; w negated when the winding flips.
    pub tangents: Option<Vec<[f32; 4]>>,
    /// Triangle list, reordered (i0, i2, i1) when the transform mirrors, so CCW is front.
    pub indices: Vec<u32>,
}

impl ImportedPrimitive {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Applies `world_from_object` to positions, normals and tangents, and reverses the winding
    /// of every triangle when the transform has a negative determinant.
    pub fn to_world_triangles(&self) -> WorldTriangles {
        let m = self.world_from_object;
        let linear = Mat3::from_mat4(m);
        let normal_matrix = linear.inverse().transpose();
        let normalize = |v: Vec3| v.try_normalize().unwrap_or(v);
        let positions = self.positions.iter().map(|p| m.transform_point3(Vec3::from(*p)).to_array()).collect();
        let normals = self.normals.iter().map(|n| normalize(normal_matrix * Vec3::from(*n)).to_array()).collect();
        let sign = if self.flips_winding { -1.0 } else { 1.0 };
        let tangents = self.tangents.as_ref().map(|ts| {
            ts.iter()
                .map(|t| {
                    let xyz = normalize(linear * Vec3::new(t[0], t[1], t[2]));
                    [xyz.x, xyz.y, xyz.z, t[3] * sign]
                })
                .collect()
        });
        let indices = if self.flips_winding {
            self.indices.chunks_exact(3).flat_map(|t| [t[0], t[2], t[1]]).collect()
        } else {
            self.indices.clone()
        };
        WorldTriangles { positions, normals, tangents, indices }
    }

    /// Object-space axis-aligned bounds (min, max) of the positions.
    pub fn object_bounds(&self) -> Option<(Vec3, Vec3)> {
        bounds(self.positions.iter().map(|p| Vec3::from(*p)))
    }

    /// World-space axis-aligned bounds (min, max).
    pub fn world_bounds(&self) -> Option<(Vec3, Vec3)> {
        bounds(self.positions.iter().map(|p| self.world_from_object.transform_point3(Vec3::from(*p))))
    }
}

fn bounds(points: impl Iterator<Item = Vec3>) -> Option<(Vec3, Vec3)> {
    points.fold(None, |acc, p| match acc {
        None => Some((p, p)),
        Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
    })
}

/// Converts a glTF texture coordinate (u, v) to softgpu's (s, t) = (u, 1 − v) for the
/// row-flipped images of [`ImportedScene::images`].
pub fn gl_texcoord(uv: [f32; 2]) -> [f32; 2] {
    [uv[0], 1.0 - uv[1]]
}

/// Camera projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    Perspective {
        /// Vertical field of view, radians.
        yfov: f32,
        aspect_ratio: Option<f32>,
        znear: f32,
        /// `None`: infinite far plane.
        zfar: Option<f32>,
    },
    Orthographic {
        xmag: f32,
        ymag: f32,
        znear: f32,
        zfar: f32,
    },
}

/// A camera placed in the scene (looks down its local −Z, +Y up).
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedCamera {
    pub name: Option<String>,
    pub projection: Projection,
    pub world_from_camera: Mat4,
}

impl ImportedCamera {
    /// The view matrix (inverse of the world transform).
    pub fn view(&self) -> Mat4 {
        self.world_from_camera.inverse()
    }
}

/// KHR_lights_punctual light types.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Directional,
    Point,
    Spot { inner_cone_angle: f32, outer_cone_angle: f32 },
}

/// A KHR_lights_punctual light in world space.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedLight {
    pub name: Option<String>,
    pub kind: LightKind,
    /// Linear RGB.
    pub color: [f32; 3],
    /// Candela (point/spot) or lux (directional).
    pub intensity: f32,
    /// `None`: infinite.
    pub range: Option<f32>,
    /// World position of the node.
    pub position: [f32; 3],
    /// World direction the light points in (the node's −Z), normalized.
    pub direction: [f32; 3],
}

/// A flattened glTF scene.
#[derive(Clone, Debug)]
pub struct ImportedScene {
    pub meshes: Vec<ImportedPrimitive>,
    pub materials: Vec<ImportedMaterial>,
    /// One texture per glTF image, rows flipped (see the module documentation), mipmapped when
    /// any sampler using it has a mipmap filter. `None` for images no material references.
    pub images: Vec<Option<Texture>>,
    pub cameras: Vec<ImportedCamera>,
    pub lights: Vec<ImportedLight>,
}

impl ImportedScene {
    /// World-space bounds of every primitive.
    pub fn world_bounds(&self) -> Option<(Vec3, Vec3)> {
        self.meshes.iter().filter_map(|m| m.world_bounds()).fold(None, |acc, (lo, hi)| match acc {
            None => Some((lo, hi)),
            Some((a, b)) => Some((a.min(lo), b.max(hi))),
        })
    }

    /// The decoded texture of a reference.
    pub fn texture(&self, r: &TextureRef) -> Option<&Texture> {
        self.images.get(r.image).and_then(|t| t.as_ref())
    }
}

/// Loads a `.gltf` or `.glb` file.
pub fn load(path: &Path) -> Result<ImportedScene, ImportError> {
    let bytes = std::fs::read(path).map_err(|source| ImportError::Io { path: path.to_owned(), source })?;
    load_from_bytes(path, &bytes)
}

/// Loads glTF from memory; `path` names the file in errors and is the base for relative URIs.
pub fn load_from_bytes(path: &Path, bytes: &[u8]) -> Result<ImportedScene, ImportError> {
    let p = || path.to_owned();
    if bytes.starts_with(b"glTF") {
        check_glb(bytes).map_err(|detail| ImportError::TruncatedGlb { path: p(), detail })?;
    }
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| ImportError::Invalid { path: p(), detail: e.to_string() })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let document = gltf.document;
    let buffers = load_buffers(path, base, &document, gltf.blob)?;

    let materials = document.materials().map(convert_material).collect::<Vec<_>>();
    let images = load_images(path, base, &document, &buffers)?;

    let mut scene = ImportedScene { meshes: Vec::new(), materials, images, cameras: Vec::new(), lights: Vec::new() };
    if let Some(s) = document.default_scene().or_else(|| document.scenes().next()) {
        for node in s.nodes() {
            visit(path, &node, Mat4::IDENTITY, &buffers, &mut scene, 0)?;
        }
    }
    Ok(scene)
}

fn check_glb(bytes: &[u8]) -> Result<(), String> {
    if bytes.len() < 12 {
        return Err(format!("{} bytes, shorter than the 12-byte header", bytes.len()));
    }
    let word = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    let length = word(8) as usize;
    if length > bytes.len() {
        return Err(format!("header says {length} bytes, file has {}", bytes.len()));
    }
    if length < 20 {
        return Err(format!("header length {length} leaves no room for the JSON chunk"));
    }
    let json_len = word(12) as usize;
    if 20 + json_len > length {
        return Err(format!("JSON chunk of {json_len} bytes runs past the {length}-byte file"));
    }
    if 20 + json_len + 8 <= length {
        let bin_len = word(20 + json_len) as usize;
        if 28 + json_len + bin_len > length {
            return Err(format!("BIN chunk of {bin_len} bytes runs past the {length}-byte file"));
        }
    }
    Ok(())
}

fn uri_path(base: &Path, uri: &str) -> PathBuf {
    base.join(percent_decode(uri))
}

fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            // Hex digits are ASCII: read bytes, never slice the string (a multi-byte character
            // may follow the '%').
            let hex = |c: u8| (c as char).to_digit(16);
            if let (Some(hi), Some(lo)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push((hi * 16 + lo) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Decodes a `data:[<mime>][;base64],<data>` URI: (mime, bytes).
fn decode_data_uri(uri: &str) -> Result<(String, Vec<u8>), String> {
    let rest = uri.strip_prefix("data:").ok_or("not a data URI")?;
    let (header, data) = rest.split_once(',').ok_or("data URI without ','")?;
    let (mime, is_base64) = match header.strip_suffix(";base64") {
        Some(m) => (m, true),
        None => (header, false),
    };
    if !is_base64 {
        return Ok((mime.to_owned(), percent_decode(data).into_bytes()));
    }
    let mut out = Vec::with_capacity(data.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in data.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' | b'\n' | b'\r' | b' ' => continue,
            _ => return Err(format!("invalid base64 byte 0x{c:02x}")),
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Ok((mime.to_owned(), out))
}

fn load_buffers(
    path: &Path,
    base: &Path,
    document: &gltf::Document,
    mut blob: Option<Vec<u8>>,
) -> Result<Vec<Vec<u8>>, ImportError> {
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let index = buffer.index();
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| ImportError::BadBuffer {
                path: path.to_owned(),
                index,
                detail: "refers to the GLB binary chunk, which is absent".into(),
            })?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                decode_data_uri(uri)
                    .map_err(|detail| ImportError::BadBuffer { path: path.to_owned(), index, detail })?
                    .1
            }
            gltf::buffer::Source::Uri(uri) => {
                let tried = uri_path(base, uri);
                std::fs::read(&tried).map_err(|e| ImportError::MissingBuffer {
                    path: path.to_owned(),
                    index,
                    uri: uri.to_owned(),
                    tried: tried.clone(),
                    detail: e.to_string(),
                })?
            }
        };
        if data.len() < buffer.length() {
            return Err(ImportError::BadBuffer {
                path: path.to_owned(),
                index,
                detail: format!("{} bytes, byteLength says {}", data.len(), buffer.length()),
            });
        }
        buffers.push(data);
    }
    Ok(buffers)
}

#[derive(Clone, Copy, Default)]
struct ImageUse {
    used: bool,
    srgb: bool,
    normal_map: bool,
    mipmaps: bool,
}

fn load_images(
    path: &Path,
    base: &Path,
    document: &gltf::Document,
    buffers: &[Vec<u8>],
) -> Result<Vec<Option<Texture>>, ImportError> {
    let mut uses = vec![ImageUse::default(); document.images().len()];
    for m in document.materials() {
        let pbr = m.pbr_metallic_roughness();
        let mut mark = |t: gltf::Texture, srgb: bool, normal: bool| {
            let u = &mut uses[t.source().index()];
            u.used = true;
            u.srgb |= srgb;
            u.normal_map |= normal;
            u.mipmaps |= uses_mipmaps(&t.sampler());
        };
        if let Some(i) = pbr.base_color_texture() {
            mark(i.texture(), true, false);
        }
        if let Some(i) = pbr.metallic_roughness_texture() {
            mark(i.texture(), false, false);
        }
        if let Some(i) = m.normal_texture() {
            mark(i.texture(), false, true);
        }
        if let Some(i) = m.occlusion_texture() {
            mark(i.texture(), false, false);
        }
        if let Some(i) = m.emissive_texture() {
            mark(i.texture(), true, false);
        }
    }
    let mut images = Vec::new();
    for image in document.images() {
        let index = image.index();
        let usage = uses[index];
        if !usage.used {
            images.push(None);
            continue;
        }
        let (name, claimed, bytes): (String, Option<String>, Vec<u8>) = match image.source() {
            gltf::image::Source::View { view, mime_type } => {
                let buf = &buffers[view.buffer().index()];
                let (start, len) = (view.offset(), view.length());
                let bytes = buf.get(start..start + len).ok_or_else(|| ImportError::BadImage {
                    path: path.to_owned(),
                    index,
                    name: image.name().unwrap_or("buffer view").to_owned(),
                    detail: format!("buffer view {}..{} outside its {}-byte buffer", start, start + len, buf.len()),
                })?;
                (
                    image.name().map(str::to_owned).unwrap_or_else(|| format!("buffer view {}", view.index())),
                    Some(mime_type.to_owned()),
                    bytes.to_vec(),
                )
            }
            gltf::image::Source::Uri { uri, mime_type } if uri.starts_with("data:") => {
                let (mime, bytes) = decode_data_uri(uri).map_err(|detail| ImportError::BadImage {
                    path: path.to_owned(),
                    index,
                    name: "data URI".into(),
                    detail,
                })?;
                let claimed = mime_type.map(str::to_owned).or(Some(mime).filter(|m| !m.is_empty()));
                ("data URI".into(), claimed, bytes)
            }
            gltf::image::Source::Uri { uri, mime_type } => {
                let tried = uri_path(base, uri);
                let bytes = std::fs::read(&tried).map_err(|e| ImportError::MissingImage {
                    path: path.to_owned(),
                    index,
                    uri: uri.to_owned(),
                    tried: tried.clone(),
                    detail: e.to_string(),
                })?;
                let claimed = mime_type.map(str::to_owned).or_else(|| mime_from_extension(uri).map(str::to_owned));
                (tried.display().to_string(), claimed, bytes)
            }
        };
        let format = if usage.srgb { TextureFormat::Srgb8Alpha8 } else { TextureFormat::Rgba8 };
        let mut texture = decode_image(&bytes, claimed.as_deref(), format).map_err(|detail| ImportError::BadImage {
            path: path.to_owned(),
            index,
            name,
            detail,
        })?;
        if usage.mipmaps {
            texture.generate_mipmaps(usage.normal_map);
        }
        images.push(Some(texture));
    }
    Ok(images)
}

fn mime_from_extension(uri: &str) -> Option<&'static str> {
    let lower = uri.to_ascii_lowercase();
    if lower.ends_with(".png") {
        Some("image/png")
    } else if lower.ends_with(".jpg") || lower.ends_with(".jpeg") {
        Some("image/jpeg")
    } else {
        None
    }
}

/// Decodes an encoded image (PNG or JPEG; `mime` is the format it claims, `None` to guess from
/// the content) into a 2D texture of `format`, rows flipped so glTF v = 0 (the first row) is at
/// softgpu t = 1. The header's dimensions are checked against [`MAX_IMAGE_SIZE`] before any
/// texel is allocated.
pub fn decode_image(bytes: &[u8], mime: Option<&str>, format: TextureFormat) -> Result<Texture, String> {
    let image_format = match mime {
        Some("image/png") => image::ImageFormat::Png,
        Some("image/jpeg") => image::ImageFormat::Jpeg,
        Some(other) => return Err(format!("unsupported image type {other:?}")),
        None => image::guess_format(bytes).map_err(|e| format!("unknown image format: {e}"))?,
    };
    let signature_ok = match image_format {
        image::ImageFormat::Png => bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
        image::ImageFormat::Jpeg => bytes.starts_with(&[0xff, 0xd8, 0xff]),
        _ => true,
    };
    if !signature_ok {
        let head: Vec<String> = bytes.iter().take(8).map(|b| format!("{b:02x}")).collect();
        return Err(format!(
            "claims to be {image_format:?} but does not start with its signature (starts {})",
            head.join(" ")
        ));
    }
    let reader = || image::ImageReader::with_format(Cursor::new(bytes), image_format);
    // Reading the header allocates no texels; the limits guard the decode as well.
    let (width, height) = reader().into_dimensions().map_err(|e| format!("invalid {image_format:?} header: {e}"))?;
    if width == 0 || height == 0 || width > MAX_IMAGE_SIZE || height > MAX_IMAGE_SIZE {
        return Err(format!("header claims {width}×{height}, outside 1..={MAX_IMAGE_SIZE}"));
    }
    let mut limited = reader();
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIZE);
    limits.max_image_height = Some(MAX_IMAGE_SIZE);
    limited.limits(limits);
    let decoded = limited.decode().map_err(|e| format!("cannot decode {image_format:?}: {e}"))?.into_rgba8();
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    let raw = decoded.as_raw();
    let mut texels = Vec::with_capacity(w * h);
    for row in (0..h).rev() {
        texels.extend(
            raw[row * w * 4..(row + 1) * w * 4]
                .chunks_exact(4)
                .map(|p| [p[0], p[1], p[2], p[3]].map(|c| c as f32 / 255.0)),
        );
    }
    Texture::from_rgba_2d(format, w as u32, h as u32, &texels).map_err(|e| e.to_string())
}

fn uses_mipmaps(sampler: &gltf::texture::Sampler) -> bool {
    use gltf::texture::MinFilter as G;
    matches!(
        sampler.min_filter(),
        None | Some(G::NearestMipmapNearest | G::LinearMipmapNearest | G::NearestMipmapLinear | G::LinearMipmapLinear)
    )
}

fn wrap(mode: gltf::texture::WrappingMode) -> WrapMode {
    match mode {
        gltf::texture::WrappingMode::Repeat => WrapMode::Repeat,
        gltf::texture::WrappingMode::ClampToEdge => WrapMode::ClampToEdge,
        gltf::texture::WrappingMode::MirroredRepeat => WrapMode::MirroredRepeat,
    }
}

/// Maps a glTF sampler to softgpu (absent filters: LINEAR_MIPMAP_LINEAR / LINEAR).
pub fn convert_sampler(sampler: &gltf::texture::Sampler) -> SamplerState {
    use gltf::texture::MinFilter as G;
    let min_filter = match sampler.min_filter() {
        Some(G::Nearest) => MinFilter::Nearest,
        Some(G::Linear) => MinFilter::Linear,
        Some(G::NearestMipmapNearest) => MinFilter::NearestMipmapNearest,
        Some(G::LinearMipmapNearest) => MinFilter::LinearMipmapNearest,
        Some(G::NearestMipmapLinear) => MinFilter::NearestMipmapLinear,
        Some(G::LinearMipmapLinear) | None => MinFilter::LinearMipmapLinear,
    };
    let mag_filter = match sampler.mag_filter() {
        Some(gltf::texture::MagFilter::Nearest) => MagFilter::Nearest,
        Some(gltf::texture::MagFilter::Linear) | None => MagFilter::Linear,
    };
    SamplerState {
        wrap_s: wrap(sampler.wrap_s()),
        wrap_t: wrap(sampler.wrap_t()),
        min_filter,
        mag_filter,
        ..SamplerState::default()
    }
}

fn texture_ref(texture: gltf::Texture, texcoord: u32) -> TextureRef {
    TextureRef { image: texture.source().index(), texcoord, sampler: convert_sampler(&texture.sampler()) }
}

fn convert_material(m: gltf::Material) -> ImportedMaterial {
    let pbr = m.pbr_metallic_roughness();
    let strength = m.emissive_strength().unwrap_or(1.0);
    ImportedMaterial {
        name: m.name().map(str::to_owned),
        base_color_factor: pbr.base_color_factor(),
        base_color: pbr.base_color_texture().map(|i| texture_ref(i.texture(), i.tex_coord())),
        metallic_factor: pbr.metallic_factor(),
        roughness_factor: pbr.roughness_factor(),
        metallic_roughness: pbr.metallic_roughness_texture().map(|i| texture_ref(i.texture(), i.tex_coord())),
        normal: m.normal_texture().map(|i| texture_ref(i.texture(), i.tex_coord())),
        normal_scale: m.normal_texture().map_or(1.0, |i| i.scale()),
        occlusion: m.occlusion_texture().map(|i| texture_ref(i.texture(), i.tex_coord())),
        occlusion_strength: m.occlusion_texture().map_or(1.0, |i| i.strength()),
        emissive: m.emissive_texture().map(|i| texture_ref(i.texture(), i.tex_coord())),
        emissive_factor: m.emissive_factor().map(|c| c * strength),
        double_sided: m.double_sided(),
        alpha_mode: match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask { cutoff: m.alpha_cutoff().unwrap_or(0.5) },
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        },
    }
}

fn visit(
    path: &Path,
    node: &gltf::Node,
    parent: Mat4,
    buffers: &[Vec<u8>],
    scene: &mut ImportedScene,
    depth: usize,
) -> Result<(), ImportError> {
    if depth > 256 {
        return Err(ImportError::Invalid { path: path.to_owned(), detail: "node hierarchy deeper than 256".into() });
    }
    let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
    if let Some(mesh) = node.mesh() {
        for primitive in mesh.primitives() {
            let p = convert_primitive(path, node, &mesh, &primitive, world, buffers)?;
            scene.meshes.push(p);
        }
    }
    if let Some(camera) = node.camera() {
        let projection = match camera.projection() {
            gltf::camera::Projection::Perspective(p) => Projection::Perspective {
                yfov: p.yfov(),
                aspect_ratio: p.aspect_ratio(),
                znear: p.znear(),
                zfar: p.zfar(),
            },
            gltf::camera::Projection::Orthographic(o) => {
                Projection::Orthographic { xmag: o.xmag(), ymag: o.ymag(), znear: o.znear(), zfar: o.zfar() }
            }
        };
        scene.cameras.push(ImportedCamera {
            name: camera.name().map(str::to_owned),
            projection,
            world_from_camera: world,
        });
    }
    if let Some(light) = node.light() {
        let kind = match light.kind() {
            gltf::khr_lights_punctual::Kind::Directional => LightKind::Directional,
            gltf::khr_lights_punctual::Kind::Point => LightKind::Point,
            gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                LightKind::Spot { inner_cone_angle, outer_cone_angle }
            }
        };
        let direction = world.transform_vector3(Vec3::NEG_Z);
        scene.lights.push(ImportedLight {
            name: light.name().map(str::to_owned),
            kind,
            color: light.color(),
            intensity: light.intensity(),
            range: light.range(),
            position: world.transform_point3(Vec3::ZERO).to_array(),
            direction: direction.try_normalize().unwrap_or(Vec3::NEG_Z).to_array(),
        });
    }
    for child in node.children() {
        visit(path, &child, world, buffers, scene, depth + 1)?;
    }
    Ok(())
}

fn convert_primitive(
    path: &Path,
    node: &gltf::Node,
    mesh: &gltf::Mesh,
    primitive: &gltf::Primitive,
    world: Mat4,
    buffers: &[Vec<u8>],
) -> Result<ImportedPrimitive, ImportError> {
    let mesh_name = mesh.name().or(node.name()).unwrap_or("mesh").to_owned();
    let err = |detail: String| ImportError::BadPrimitive {
        path: path.to_owned(),
        mesh: mesh.index(),
        name: mesh_name.clone(),
        primitive: primitive.index(),
        detail,
    };
    let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.as_slice()));
    let positions: Vec<[f32; 3]> =
        reader.read_positions().ok_or_else(|| err("no POSITION attribute".into()))?.collect();
    let n = positions.len();
    let check_len = |what: &str, len: usize| {
        if len == n {
            Ok(())
        } else {
            Err(err(format!("{what} has {len} elements, POSITION has {n}")))
        }
    };
    let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(|r| r.collect());
    let tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(|r| r.collect());
    let texcoords0: Option<Vec<[f32; 2]>> = reader.read_tex_coords(0).map(|r| r.into_f32().collect());
    let texcoords1: Option<Vec<[f32; 2]>> = reader.read_tex_coords(1).map(|r| r.into_f32().collect());
    let colors: Option<Vec<[f32; 4]>> = reader.read_colors(0).map(|r| r.into_rgba_f32().collect());
    for (what, len) in [
        ("NORMAL", normals.as_ref().map(Vec::len)),
        ("TANGENT", tangents.as_ref().map(Vec::len)),
        ("TEXCOORD_0", texcoords0.as_ref().map(Vec::len)),
        ("TEXCOORD_1", texcoords1.as_ref().map(Vec::len)),
        ("COLOR_0", colors.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len {
            check_len(what, len)?;
        }
    }
    let raw: Vec<u32> = match reader.read_indices() {
        Some(r) => r.into_u32().collect(),
        None => (0..n as u32).collect(),
    };
    if let Some(bad) = raw.iter().find(|&&i| i as usize >= n) {
        return Err(err(format!("index {bad} out of range for {n} vertices")));
    }
    use gltf::mesh::Mode;
    let mut indices = match primitive.mode() {
        Mode::Triangles => raw.chunks_exact(3).flatten().copied().collect::<Vec<_>>(),
        Mode::TriangleStrip => (2..raw.len())
            .flat_map(|i| if i % 2 == 0 { [raw[i - 2], raw[i - 1], raw[i]] } else { [raw[i - 1], raw[i - 2], raw[i]] })
            .collect(),
        Mode::TriangleFan => (2..raw.len()).flat_map(|i| [raw[0], raw[i - 1], raw[i]]).collect(),
        other => return Err(err(format!("unsupported primitive mode {other:?} (only triangles, strips and fans)"))),
    };

    let mut prim = ImportedPrimitive {
        name: format!("{}/{mesh_name}#{}", node.name().unwrap_or("node"), primitive.index()),
        world_from_object: world,
        positions,
        normals: Vec::new(),
        tangents,
        texcoords0,
        texcoords1,
        colors,
        indices: Vec::new(),
        material: primitive.material().index(),
        flips_winding: world.determinant() < 0.0,
        tangents_generated: false,
    };
    match normals {
        Some(normals) => {
            prim.normals = normals;
            prim.indices = std::mem::take(&mut indices);
        }
        None => flat_normals(&mut prim, &indices),
    }
    generate_missing_tangents(&mut prim);
    Ok(prim)
}

/// Fills in MikkTSpace tangents for a primitive with normals and TEXCOORD_0 but no TANGENT (the
/// glTF spec's recommendation), on the texcoords (u, 1 − v). Degenerate triangles are left to
/// MikkTSpace (it skips them); vertices it never reaches keep the tangent (1, 0, 0, 1). Where
/// MikkTSpace gives up, `tangents` stays `None` (the import does not fail for it).
fn generate_missing_tangents(prim: &mut ImportedPrimitive) {
    let Some(uv) = prim.texcoords0.as_ref() else { return };
    if prim.tangents.is_some() || prim.indices.is_empty() {
        return;
    }
    let mut mesh = crate::mesh_tools::TriangleMesh {
        positions: std::mem::take(&mut prim.positions),
        normals: std::mem::take(&mut prim.normals),
        texcoords: uv.iter().map(|&t| gl_texcoord(t)).collect(),
        tangents: None,
        indices: std::mem::take(&mut prim.indices),
    };
    let generated = crate::mesh_tools::generate_tangents(&mut mesh).is_ok();
    prim.positions = mesh.positions;
    prim.normals = mesh.normals;
    prim.indices = mesh.indices;
    if generated {
        prim.tangents = mesh.tangents;
        prim.tangents_generated = true;
    }
}

/// Unwelds the vertices per triangle and gives each its face normal (glTF: flat normals when
/// NORMAL is absent).
fn flat_normals(prim: &mut ImportedPrimitive, indices: &[u32]) {
    fn gather<T: Copy>(v: &[T], indices: &[u32]) -> Vec<T> {
        indices.iter().map(|&i| v[i as usize]).collect()
    }
    let positions = gather(&prim.positions, indices);
    let mut normals = Vec::with_capacity(positions.len());
    for t in positions.chunks_exact(3) {
        let [a, b, c] = [Vec3::from(t[0]), Vec3::from(t[1]), Vec3::from(t[2])];
        let n = (b - a).cross(c - a).try_normalize().unwrap_or(Vec3::Z).to_array();
        normals.extend([n; 3]);
    }
    prim.tangents = prim.tangents.as_deref().map(|v| gather(v, indices));
    prim.texcoords0 = prim.texcoords0.as_deref().map(|v| gather(v, indices));
    prim.texcoords1 = prim.texcoords1.as_deref().map(|v| gather(v, indices));
    prim.colors = prim.colors.as_deref().map(|v| gather(v, indices));
    prim.positions = positions;
    prim.normals = normals;
    prim.indices = (0..indices.len() as u32).collect();
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base64(bytes: &[u8]) -> String {
        const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut out = String::new();
        for c in bytes.chunks(3) {
            let n = (c[0] as u32) << 16 | (*c.get(1).unwrap_or(&0) as u32) << 8 | *c.get(2).unwrap_or(&0) as u32;
            for k in 0..4 {
                if k <= c.len() {
                    out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    out.push('=');
                }
            }
        }
        out
    }

    /// A four-vertex square (z = 0, CCW seen from +z) as a data URI, with `mode` and no normals,
    /// under a node scaled by `scale`, plus a camera and a spot light.
    fn document(mode: u32, scale: [f32; 3]) -> String {
        let positions: [[f32; 3]; 4] = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
        let bytes: Vec<u8> = positions.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,
            "scenes":[{{"nodes":[0,1,2]}}],
            "nodes":[{{"mesh":0,"name":"square","scale":{scale:?}}},
                     {{"camera":0,"translation":[0,0,5]}},
                     {{"extensions":{{"KHR_lights_punctual":{{"light":0}}}},"translation":[1,2,3],
                       "rotation":[-0.7071068,0,0,0.7071068]}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"mode":{mode}}}]}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3",
                           "min":[0,0,0],"max":[1,1,0]}}],
            "bufferViews":[{{"buffer":0,"byteLength":48}}],
            "buffers":[{{"byteLength":48,"uri":"data:application/octet-stream;base64,{}"}}],
            "cameras":[{{"type":"perspective","perspective":{{"yfov":0.8,"znear":0.1,"zfar":100}}}}],
            "extensionsUsed":["KHR_lights_punctual"],
            "extensions":{{"KHR_lights_punctual":{{"lights":[{{"type":"spot","color":[1,0.5,0.25],
                "intensity":7,"range":20,"spot":{{"innerConeAngle":0.2,"outerConeAngle":0.6}}}}]}}}}}}"#,
            base64(&bytes)
        )
    }

    fn load_doc(mode: u32, scale: [f32; 3]) -> Result<ImportedScene, ImportError> {
        load_from_bytes(Path::new("synthetic.gltf"), document(mode, scale).as_bytes())
    }

    #[test]
    fn strips_and_fans_become_ccw_triangles_with_flat_normals() {
        // Strip 0 1 2 3: triangles (0 1 2) and (2 1 3), both CCW from +z; the list keeps (0 1 2)
        // and drops the incomplete rest.
        for mode in [5, 4] {
            let scene = load_doc(mode, [1.0, 1.0, 1.0]).unwrap();
            let m = &scene.meshes[0];
            let expected = if mode == 5 { 2 } else { 1 };
            assert_eq!(m.triangle_count(), expected, "mode {mode}");
            assert!(m.normals.iter().all(|n| *n == [0.0, 0.0, 1.0]), "mode {mode}: {:?}", m.normals);
            assert!(!m.flips_winding);
        }
        let scene = load_doc(6, [1.0, 1.0, 1.0]).unwrap();
        assert_eq!(scene.meshes[0].triangle_count(), 2);
        // Fan 0 1 2 3 → (0 1 2) and (0 2 3): the second is CW, so its flat normal is −z.
        assert_eq!(scene.meshes[0].normals[0], [0.0, 0.0, 1.0]);
        assert_eq!(scene.meshes[0].normals[3], [0.0, 0.0, -1.0]);
    }

    #[test]
    fn mirrored_node_reverses_world_winding() {
        let scene = load_doc(5, [-1.0, 1.0, 1.0]).unwrap();
        let m = &scene.meshes[0];
        assert!(m.flips_winding);
        let w = m.to_world_triangles();
        for t in w.indices.chunks_exact(3) {
            let p = |i: u32| Vec3::from(w.positions[i as usize]);
            let face = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
            let n = Vec3::from(w.normals[t[0] as usize]);
            assert!(face.dot(n) > 0.0);
        }
    }

    #[test]
    fn camera_and_spot_light() {
        let scene = load_doc(4, [1.0, 1.0, 1.0]).unwrap();
        assert_eq!(scene.cameras.len(), 1);
        let c = &scene.cameras[0];
        assert_eq!(
            c.projection,
            Projection::Perspective { yfov: 0.8, aspect_ratio: None, znear: 0.1, zfar: Some(100.0) }
        );
        assert_eq!(c.view().transform_point3(Vec3::new(0.0, 0.0, 5.0)), Vec3::ZERO);
        assert_eq!(scene.lights.len(), 1);
        let l = &scene.lights[0];
        assert_eq!(l.kind, LightKind::Spot { inner_cone_angle: 0.2, outer_cone_angle: 0.6 });
        assert_eq!((l.color, l.intensity, l.range), ([1.0, 0.5, 0.25], 7.0, Some(20.0)));
        assert_eq!(l.position, [1.0, 2.0, 3.0]);
        // Rotated −90° about x: the light's −Z points down −Y.
        assert!((Vec3::from(l.direction) - Vec3::NEG_Y).length() < 1e-5, "{:?}", l.direction);
    }

    #[test]
    fn points_and_lines_are_unsupported() {
        for mode in [0, 1, 2, 3] {
            let e = load_doc(mode, [1.0, 1.0, 1.0]).unwrap_err();
            assert!(matches!(e, ImportError::BadPrimitive { .. }), "{e}");
            assert!(e.to_string().contains("synthetic.gltf") && e.to_string().contains("unsupported"), "{e}");
        }
    }

    #[test]
    fn data_uri_base64_round_trips() {
        let bytes: Vec<u8> = (0..=255).collect();
        for n in [0, 1, 2, 3, 100, 256] {
            let (mime, got) = decode_data_uri(&format!("data:x/y;base64,{}", base64(&bytes[..n]))).unwrap();
            assert_eq!((mime.as_str(), got.as_slice()), ("x/y", &bytes[..n]));
        }
    }
}
