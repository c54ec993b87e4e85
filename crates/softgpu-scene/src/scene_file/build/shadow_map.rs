//! `shadow = "map"` in scene files: the light's depth map rendered each frame (an offscreen pass into a depth texture, or six into a depth cube) and its contribution added in the gated, Williams' or stencil form, through `softgpu_techniques::shadow_map`.

use super::*;
use softgpu_techniques::shadow_map::{
    ambient_of, depth_pass_framebuffer, depth_pass_program, depth_pass_state, gated_env, matte_env,
    normal_offset_texcoords, omni_direction_texgen, shadow_lookup_from_texcoords, shadow_sampler, stencil_lit_state,
    stencil_mark_sampler, stencil_mark_state, williams_env, LightView, OmniShadowShading, Pcss, ProgramFilter,
    ShadowBias, ShadowFilter, ShadowedShading,
};

impl Builder<'_> {
    /// The world-space bounding sphere (centre, radius) of every object this frame.
    fn world_bounds(&self) -> (Vec3, f32) {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for (object, o) in self.res.objects.iter().enumerate() {
            let world = self.world_from_object(object);
            for p in o.parts.iter().flat_map(|p| &p.mesh.positions) {
                let w = world.transform_point3(Vec3::from(*p));
                lo = lo.min(w);
                hi = hi.max(w);
            }
        }
        if !lo.is_finite() || !hi.is_finite() {
            return (Vec3::ZERO, 1.0);
        }
        ((lo + hi) * 0.5, ((hi - lo).length() * 0.5).max(1e-3))
    }

    /// Depth passes of the casters from `light_view` into `texture`'s face `face`.
    fn depth_pass(
        &mut self,
        light_view: &LightView,
        bias: &ShadowBias,
        size: u32,
        texture: usize,
        face: u32,
        name: String,
    ) {
        let mut steps = vec![Step::Pass(name), Step::Clear(ClearCommand { depth: Some(1.0), ..Default::default() })];
        for object in 0..self.res.objects.len() {
            if !self.file.objects[object].get_ref().cast_shadows {
                continue;
            }
            let world = self.world_from_object(object);
            for part in 0..self.res.objects[object].parts.len() {
                let mesh = self.mesh(object, part, &[0]);
                let program = self.program(depth_pass_program(light_view, world));
                steps.push(Step::Draw { mesh, program, state: depth_pass_state(bias), texturing: None });
            }
        }
        self.scene.steps.push(Step::Offscreen(OffscreenPass {
            framebuffer: depth_pass_framebuffer(size),
            steps,
            texture,
            face,
            depth: true,
        }));
    }

    /// `shadow = "map"` for light `light`: its depth map rendered this frame (Step::Offscreen into
    /// a depth texture, six for a point light's cube), then the light's contribution added with
    /// the comparison applied in `form`.
    pub(super) fn shadow_map_light(
        &mut self,
        objects: &[usize],
        view: &View,
        light: usize,
        light_name: &str,
    ) -> Result<(), SceneFileError> {
        let def = self.file.lights[light].get_ref();
        let default = default_shadow_map();
        let m = def.shadow_map.as_ref().map_or(&default, |m| m.get_ref());
        let size = *m.size.get_ref();
        let bias = ShadowBias {
            constant: *m.bias.constant.get_ref(),
            slope: *m.bias.slope.get_ref(),
            units: *m.bias.units.get_ref(),
            normal_offset: *m.bias.normal_offset.get_ref(),
        };
        let (centre, radius) = self.world_bounds();
        let (position, gl_light) = self.lights[light];
        let form = *m.form.get_ref();
        let filter = *m.filter.get_ref();
        // The map and the lookup of each object.
        enum Lookup {
            Map(LightView),
            Cube { position: Vec3, near: f32, far: f32 },
        }
        let lookup = match def.kind {
            LightKind::Point => {
                let p = position.truncate();
                let far = (p - centre).length() + radius * 1.01;
                let near = (far * 0.01).max(1e-3);
                let cube = Texture::new(TextureTarget::Cube, TextureFormat::Depth24, size, size, 1)
                    .map_err(|e| self.source.error(m.size.span(), format!("shadow map: {e}")))?;
                self.scene.textures.push(cube);
                let texture = self.scene.textures.len() - 1;
                for face in 0..6 {
                    let lv = LightView::cube_face(p, face, near, far);
                    self.depth_pass(
                        &lv,
                        &bias,
                        size,
                        texture,
                        face as u32,
                        format!("shadow map: {light_name} face {face}"),
                    );
                }
                (Lookup::Cube { position: p, near, far }, texture)
            }
            LightKind::Spot => {
                let p = position.truncate();
                let d = Vec3::from(gl_light.spot_direction).normalize_or(Vec3::NEG_Y);
                let up = if d.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
                let fov = m.fov.as_ref().map_or((2.0 * gl_light.spot_cutoff).min(160.0), |f| *f.get_ref());
                let distance = (centre - p).length();
                let far = distance + radius * 1.01;
                let near = (distance - radius).max(far * 0.1);
                let lv = LightView::spot(p, p + d, up, fov, near, far);
                (Lookup::Map(lv), self.depth_map_texture(size, m)?)
            }
            LightKind::Directional => {
                let d = -position.truncate();
                let lv = LightView::directional(d, centre, radius * 1.01, radius * 1.02);
                (Lookup::Map(lv), self.depth_map_texture(size, m)?)
            }
        };
        let (lookup, texture) = lookup;
        if let Lookup::Map(lv) = &lookup {
            self.depth_pass(lv, &bias, size, texture, 0, format!("shadow map: {light_name}"));
        }
        let eye_lights = self.eye_lights(&[light], view);
        let sampler = shadow_sampler(
            if filter == ShadowFilterDef::Hardware2x2 { ShadowFilter::Linear } else { ShadowFilter::Nearest },
            CompareFunction::LessEqual,
        );
        if form == ShadowFormDef::Stencil {
            self.scene.steps.push(Step::Pass(format!("shadow stencil: {light_name}")));
            self.scene.steps.push(Step::Clear(ClearCommand { stencil: Some(0), ..Default::default() }));
        } else {
            self.scene.steps.push(Step::Pass(format!("light: {light_name}")));
        }
        // One pass of lit draws, two for the stencil form (`mark`: its marking pass first).
        let passes: &[bool] = if form == ShadowFormDef::Stencil { &[true, false] } else { &[false] };
        for &mark in passes {
            if form == ShadowFormDef::Stencil && !mark {
                self.scene.steps.push(Step::Pass(format!("light: {light_name}")));
            }
            for &object in objects {
                let world = self.world_from_object(object);
                for part in 0..self.res.objects[object].parts.len() {
                    let shading = self.shading(&self.res.objects[object].parts[part].material);
                    if !shading.lit {
                        continue;
                    }
                    let cull = if shading.two_sided { CullMode::None } else { CullMode::Back };
                    let mut lighting = self.lighting(&shading, eye_lights.clone(), false);
                    lighting.separate_specular = false;
                    let unit0 = match &lookup {
                        Lookup::Map(lv) => shadow_lookup_from_texcoords(lv, world, &bias),
                        Lookup::Cube { position, .. } => omni_direction_texgen(*position, view.eye_from_world),
                    };
                    let mesh = self.lookup_mesh(object, part, bias.normal_offset);
                    let mut texture_units = vec![unit0];
                    let mut units = vec![];
                    let gated = form == ShadowFormDef::Gated;
                    let program_filter = matches!(lookup, Lookup::Cube { .. })
                        || matches!(filter, ShadowFilterDef::Pcf(_) | ShadowFilterDef::Pcss);
                    if program_filter {
                        let ambient = ambient_of(&lighting);
                        let fragment: Arc<dyn SampledFragmentProgram + Send> = match (&lookup, filter) {
                            (Lookup::Cube { near, far, .. }, _) => {
                                Arc::new(OmniShadowShading { near: *near, far: *far, bias: bias.constant, ambient })
                            }
                            (_, ShadowFilterDef::Pcf(n)) => {
                                Arc::new(ShadowedShading { filter: ProgramFilter::Pcf(n), ambient })
                            }
                            _ => {
                                let (near, far, fov) = match &lookup {
                                    Lookup::Map(lv) => spot_frustum(lv),
                                    Lookup::Cube { .. } => unreachable!("matched above"),
                                };
                                let params = Pcss {
                                    light_size: *m.light_size.get_ref() / (2.0 * (fov * 0.5).tan()),
                                    near,
                                    far,
                                    search_kernel: 6,
                                    filter_kernel: 6,
                                    max_texels: 48.0,
                                };
                                Arc::new(ShadowedShading { filter: ProgramFilter::Pcss(params), ambient })
                            }
                        };
                        let vertex = FixedFunction {
                            eye_from_object: view.eye_from_world * world,
                            clip_from_eye: view.clip_from_eye,
                            lighting,
                            clip_planes: Vec::new(),
                            texture_units,
                        };
                        let state = RenderState { cull, ..shadow_volume::lit_pass_state(StencilState::default()) };
                        self.scene.steps.push(Step::SampledProgramDraw {
                            mesh,
                            vertex: Shared::new(Arc::new(vertex) as Arc<dyn softgpu::VertexProgram + Send>),
                            fragment: Shared::new(fragment),
                            textures: vec![texture],
                            state,
                        });
                        continue;
                    }
                    let matte = |env, sampler| {
                        Some(SceneTextureUnit { texture, sampler, env, shader: TextureShader::Standard })
                    };
                    let state = if mark {
                        lighting.enabled = false;
                        let mark_sampler = SamplerState {
                            min_filter: sampler.min_filter,
                            mag_filter: sampler.mag_filter,
                            ..stencil_mark_sampler()
                        };
                        units.push(matte(matte_env(), mark_sampler));
                        RenderState { cull, ..stencil_mark_state() }
                    } else {
                        if gated {
                            units.push(matte(gated_env(ambient_of(&lighting)), sampler));
                        } else {
                            // Williams and stencil: the lit pass is ungated; unit 0 stays unused.
                            units.push(None);
                        }
                        if let Some((t, s)) = shading.texture {
                            texture_units.push(TexCoordUnit::default());
                            units.push(Some(SceneTextureUnit {
                                texture: t,
                                sampler: s,
                                env: TexEnv { mode: TexEnvMode::Modulate, ..Default::default() },
                                shader: TextureShader::Standard,
                            }));
                        }
                        let stencil = if form == ShadowFormDef::Stencil {
                            stencil_lit_state().stencil
                        } else {
                            StencilState::default()
                        };
                        RenderState { cull, ..shadow_volume::lit_pass_state(stencil) }
                    };
                    let program = self.program(FixedFunction {
                        eye_from_object: view.eye_from_world * world,
                        clip_from_eye: view.clip_from_eye,
                        lighting,
                        clip_planes: Vec::new(),
                        texture_units,
                    });
                    let texturing = Some(SceneTexturing { units, ..Default::default() });
                    self.scene.steps.push(Step::Draw { mesh, program, state, texturing });
                }
            }
        }
        if form == ShadowFormDef::Williams {
            // The matte multiplies everything drawn so far: the attenuation after reflection.
            self.scene.steps.push(Step::Pass(format!("shadow matte: {light_name}")));
            let Lookup::Map(lv) = &lookup else { return Ok(()) };
            for &object in objects {
                let world = self.world_from_object(object);
                for part in 0..self.res.objects[object].parts.len() {
                    let shading = self.shading(&self.res.objects[object].parts[part].material);
                    let cull = if shading.two_sided { CullMode::None } else { CullMode::Back };
                    let mesh = self.lookup_mesh(object, part, bias.normal_offset);
                    let program = self.program(FixedFunction {
                        eye_from_object: view.eye_from_world * world,
                        clip_from_eye: view.clip_from_eye,
                        texture_units: vec![shadow_lookup_from_texcoords(lv, world, &bias)],
                        ..Default::default()
                    });
                    let units = vec![Some(SceneTextureUnit {
                        texture,
                        sampler,
                        env: williams_env(),
                        shader: TextureShader::Standard,
                    })];
                    let texturing = Some(SceneTexturing { units, ..Default::default() });
                    self.scene.steps.push(Step::Draw {
                        mesh,
                        program,
                        state: RenderState { cull, ..multiply_state() },
                        texturing,
                    });
                }
            }
        }
        Ok(())
    }

    fn depth_map_texture(&mut self, size: u32, m: &ShadowMapDef) -> Result<usize, SceneFileError> {
        let map = Texture::new(TextureTarget::D2, TextureFormat::Depth24, size, size, 1)
            .map_err(|e| self.source.error(m.size.span(), format!("shadow map: {e}")))?;
        self.scene.textures.push(map);
        Ok(self.scene.textures.len() - 1)
    }

    /// The part's mesh with texture coordinate set 0 its positions moved `offset` along the
    /// normals (the shadow lookup's) and set 1 its own texture coordinates.
    fn lookup_mesh(&mut self, object: usize, part: usize, offset: f32) -> usize {
        let m = &self.res.objects[object].parts[part].mesh;
        let coords = normal_offset_texcoords(&m.positions, &m.normals, offset);
        let mut mesh = m.to_mesh();
        let uv = mesh.attributes.texcoords.first().cloned().unwrap_or(Attribute::Constant([0.0, 0.0, 0.0, 1.0]));
        mesh.attributes.texcoords = vec![Attribute::PerVertex(coords), uv];
        self.scene.meshes.push(mesh);
        self.scene.meshes.len() - 1
    }
}

/// The defaults of `[lights.shadow_map]`.
fn default_shadow_map() -> ShadowMapDef {
    ShadowMapDef {
        size: toml::Spanned::new(0..0, 1024),
        bias: ShadowBiasDef::default(),
        filter: toml::Spanned::new(0..0, ShadowFilterDef::default()),
        form: toml::Spanned::new(0..0, ShadowFormDef::default()),
        fov: None,
        light_size: toml::Spanned::new(0..0, 0.5),
    }
}

/// One additive blend of a source with the destination colour: DST_COLOR · src (Williams' matte
/// multiplies the image so far).
fn multiply_state() -> RenderState {
    let mul = BlendComponent {
        src_factor: BlendFactor::DstColor,
        dst_factor: BlendFactor::Zero,
        equation: BlendEquation::Add,
    };
    RenderState {
        depth: DepthState { test_enabled: true, compare: CompareFunction::Equal, write_enabled: false },
        blend: BlendState { enabled: true, color: mul, alpha: mul, constant: [0.0; 4] },
        ..Default::default()
    }
}

/// A spot light view's (near, far, fov_y in radians), read back from its projection.
fn spot_frustum(lv: &LightView) -> (f32, f32, f32) {
    let p = lv.clip_from_light;
    let (a, b) = (p.z_axis.z, p.w_axis.z);
    let near = b / (a - 1.0);
    let far = b / (a + 1.0);
    let fov = 2.0 * (1.0 / p.y_axis.y).atan();
    (near, far, fov)
}
