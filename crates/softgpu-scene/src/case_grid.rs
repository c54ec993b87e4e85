//! Mechanism scenes as labelled grids: each reference case (softgpu-cases) is drawn into its own
//! cell through a viewport and scissor, with its name printed under it.

use glam::Mat4;
use softgpu::{
    Attribute, ClearCommand, FixedFunction, FramebufferDescriptor, Rect, RenderState, Texture, VertexAttributes,
    Viewport,
};
use softgpu_cases::{Case, CaseCommand};

use crate::font::{text_mesh, text_width};
use crate::{Mesh, Scene, SceneTextureUnit, SceneTexturing, Step};

/// Height of the label strip under each cell, in pixels.
const LABEL: u32 = 12;

/// Lays out `cases` in a grid of `columns`, each cell `cell` pixels square, labels under them.
/// The cases' own framebuffers must be square; each case's clears become scissored clears of its
/// cell and its draws get the cell as viewport and scissor.
pub fn case_grid(name: &str, description: &str, cases: &[Case], columns: u32, cell: u32) -> Scene {
    case_grid_with(name, description, cases, columns, cell, false)
}

/// [`case_grid`], optionally showing each cell's stencil values as colours afterwards (one
/// stencil-EQUAL quad per value 0..=255, hue by value, black for 0).
pub fn case_grid_with(
    name: &str,
    description: &str,
    cases: &[Case],
    columns: u32,
    cell: u32,
    show_stencil: bool,
) -> Scene {
    let rows = (cases.len() as u32).div_ceil(columns).max(1);
    let (width, height) = (columns * cell, rows * (cell + LABEL));
    let mut scene = Scene {
        name: name.to_string(),
        description: description.to_string(),
        framebuffer: FramebufferDescriptor::rgba8_d24_s8(width, height),
        meshes: Vec::new(),
        programs: vec![FixedFunction::new(
            Mat4::IDENTITY,
            Mat4::orthographic_rh_gl(0.0, width as f32, 0.0, height as f32, -1.0, 1.0),
        )],
        textures: Vec::new(),
        steps: vec![Step::Clear(ClearCommand::all([0.12, 0.12, 0.14, 1.0], 1.0, 0))],
    };
    for (n, case) in cases.iter().enumerate() {
        let (col, row) = (n as u32 % columns, n as u32 / columns);
        let x = (col * cell) as i32;
        let y = (height - (row + 1) * (cell + LABEL) + LABEL) as i32;
        let cell_rect = Rect::new(x, y, cell, cell);
        let case_size = case.framebuffer.width as f32;
        let scale = cell as f32 / case_size;
        let texture_base = scene.textures.len();
        for t in &case.textures {
            let mut texture =
                Texture::new(t.target, t.format, t.width, t.height, t.depth).expect("case textures are valid");
            for image in &t.images {
                texture.upload_face(image.face, image.level, &image.texels).expect("case images are valid");
            }
            if t.generate_mipmaps {
                texture.generate_mipmaps(false);
            }
            scene.textures.push(texture);
        }
        scene.steps.push(Step::Pass(case.name.clone()));
        for command in &case.commands {
            match command {
                CaseCommand::Pass { .. } | CaseCommand::CopyTexSubImage(_) => {}
                CaseCommand::Clear(c) => {
                    scene.steps.push(Step::Clear(ClearCommand { scissor: Some(cell_rect), ..*c }));
                }
                CaseCommand::Draw(d) => {
                    let vp = d
                        .state
                        .viewport
                        .unwrap_or_else(|| Viewport::full(case.framebuffer.width, case.framebuffer.height));
                    let viewport = Viewport {
                        x: x as f32 + vp.x * scale,
                        y: y as f32 + vp.y * scale,
                        width: vp.width * scale,
                        height: vp.height * scale,
                        ..vp
                    };
                    let scissor = match d.state.scissor {
                        Some(s) => Rect::new(
                            x + (s.x as f32 * scale) as i32,
                            y + (s.y as f32 * scale) as i32,
                            (s.width as f32 * scale) as u32,
                            (s.height as f32 * scale) as u32,
                        ),
                        None => cell_rect,
                    };
                    let state = RenderState {
                        viewport: Some(viewport),
                        scissor: Some(intersect(scissor, cell_rect)),
                        ..d.state
                    };
                    scene.programs.push(FixedFunction {
                        eye_from_object: Mat4::from_cols_array(&d.modelview),
                        clip_from_eye: Mat4::from_cols_array(&d.projection),
                        lighting: d.lighting.clone(),
                        clip_planes: d.clip_planes.clone(),
                        texture_units: d.texture_units.iter().map(|u| u.coords.clone()).collect(),
                    });
                    let mut attributes =
                        VertexAttributes::from_positions(d.vertices.iter().map(|v| v.position).collect());
                    attributes.colors = Attribute::PerVertex(d.vertices.iter().map(|v| v.color).collect());
                    attributes.normals = Attribute::PerVertex(d.vertices.iter().map(|v| v.normal).collect());
                    attributes.texcoords = (0..d.texture_units.len())
                        .map(|u| {
                            Attribute::PerVertex(
                                d.vertices
                                    .iter()
                                    .map(|v| v.texcoords.get(u).copied().unwrap_or([0.0, 0.0, 0.0, 1.0]))
                                    .collect(),
                            )
                        })
                        .collect();
                    attributes.secondary_colors =
                        Attribute::PerVertex(d.vertices.iter().map(|v| v.secondary_color).collect());
                    attributes.fog_coordinates =
                        Attribute::PerVertex(d.vertices.iter().map(|v| v.fog_coordinate).collect());
                    scene.meshes.push(Mesh { attributes, indices: d.indices.clone(), topology: d.topology });
                    let color_sum = d.color_sum || (d.lighting.enabled && d.lighting.separate_specular);
                    let texturing =
                        (!d.texture_units.is_empty() || color_sum || d.fog.is_some()).then(|| SceneTexturing {
                            units: d
                                .texture_units
                                .iter()
                                .map(|u| {
                                    u.texture.map(|t| SceneTextureUnit {
                                        texture: texture_base + t,
                                        sampler: u.sampler,
                                        env: u.env,
                                        shader: u.shader,
                                    })
                                })
                                .collect(),
                            precision: Default::default(),
                            register_combiners: None,
                            color_sum,
                            fog: d.fog,
                        });
                    scene.steps.push(Step::Draw {
                        mesh: scene.meshes.len() - 1,
                        program: scene.programs.len() - 1,
                        state,
                        texturing,
                    });
                }
            }
        }
        if show_stencil {
            let (x0, y0, x1, y1) = (x as f32, y as f32, (x + cell as i32) as f32, (y + cell as i32) as f32);
            for value in 0..=255u32 {
                let color = if value == 0 { [0.0, 0.0, 0.0, 1.0] } else { hue(value) };
                scene
                    .meshes
                    .push(crate::mesh::quad([[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]], [color; 4]));
                let state = RenderState {
                    scissor: Some(cell_rect),
                    stencil: softgpu::StencilState::both(softgpu::StencilFaceState {
                        compare: softgpu::CompareFunction::Equal,
                        reference: value,
                        ..Default::default()
                    }),
                    ..Default::default()
                };
                scene.steps.push(Step::Draw { mesh: scene.meshes.len() - 1, program: 0, state, texturing: None });
            }
        }
        // The label: the case name without its mechanism, shrunk to fit the cell.
        let label = case.name.split_once('/').map_or(case.name.as_str(), |(_, n)| n);
        let mut text = label.to_string();
        while text.len() > 1 && text_width(&text, 1.0) > cell as f32 - 2.0 {
            text.pop();
        }
        scene.meshes.push(text_mesh(&text, x as f32 + 2.0, y as f32 - LABEL as f32 + 2.0, 1.0, [0.9, 0.9, 0.85, 1.0]));
        scene.steps.push(Step::Draw {
            mesh: scene.meshes.len() - 1,
            program: 0,
            state: RenderState::default(),
            texturing: None,
        });
    }
    // Make the picture opaque: the cases' alpha is data, but a PNG viewer would composite it.
    scene.steps.push(Step::Pass("opaque-alpha".into()));
    scene.steps.push(Step::Clear(ClearCommand {
        color: Some([0.0, 0.0, 0.0, 1.0]),
        color_mask: softgpu::ColorMask { r: false, g: false, b: false, a: true },
        ..Default::default()
    }));
    scene
}

/// A bright colour for a stencil value: hue around the wheel by value.
fn hue(value: u32) -> [f32; 4] {
    let h = (value as f32 * 0.618_034).fract() * 6.0;
    let x = 1.0 - (h % 2.0 - 1.0).abs();
    let (r, g, b) = match h as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [0.2 + 0.8 * r, 0.2 + 0.8 * g, 0.2 + 0.8 * b, 1.0]
}

fn intersect(a: Rect, b: Rect) -> Rect {
    let x0 = a.x.max(b.x);
    let y0 = a.y.max(b.y);
    let x1 = (a.x + a.width as i32).min(b.x + b.width as i32);
    let y1 = (a.y + a.height as i32).min(b.y + b.height as i32);
    Rect::new(x0, y0, (x1 - x0).max(0) as u32, (y1 - y0).max(0) as u32)
}
