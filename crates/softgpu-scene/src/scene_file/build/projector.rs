//! `[[projectors]]` in scene files: a slide projector's optional depth map and its light added over the image, through `softgpu_techniques::projector`.

use super::*;
use softgpu_techniques::projector::{
    depth_pass_state as projector_depth_state, gate_sampler, gate_texture, pass_state as projector_pass_state,
    shadow_map_texture, shadow_sampler as projector_shadow_sampler, slide_sampler, GATE_UNIT, SHADOW_UNIT, SLIDE_UNIT,
};
use softgpu_techniques::shadow_map::depth_pass_framebuffer;

impl Builder<'_> {
    /// A `[[projectors]]` entry: its depth map (with `shadow`), then its light added over the
    /// image at depth EQUAL, MODULATEd by the slide and the q gate.
    pub(super) fn projector(&mut self, objects: &[usize], view: &View, def: &ProjectorDef) {
        let slide = self.res.texture_index[def.texture.get_ref()];
        let level = self.scene.textures[slide].level(0, 0);
        let projector = projector_of(def, level.width as f32 / level.height.max(1) as f32);
        let mipmapped = self.file.textures.get(def.texture.get_ref()).is_some_and(|t| t.get_ref().mipmaps);
        let slide_sampler =
            slide_sampler(MagFilter::Linear, if mipmapped { MinFilter::LinearMipmapLinear } else { MinFilter::Linear });
        let gate = gate_texture().expect("a 1×1 texture");
        self.scene.textures.push(gate);
        let gate = self.scene.textures.len() - 1;
        let shadow = def.shadow.then(|| {
            let size = *def.shadow_size.get_ref();
            let map = shadow_map_texture(size).expect("checked size");
            self.scene.textures.push(map);
            let map = self.scene.textures.len() - 1;
            let mut steps = vec![
                Step::Pass("projector depth".to_string()),
                Step::Clear(ClearCommand { depth: Some(1.0), ..Default::default() }),
            ];
            for object in 0..self.res.objects.len() {
                if !self.file.objects[object].get_ref().cast_shadows {
                    continue;
                }
                let world = self.world_from_object(object);
                for part in 0..self.res.objects[object].parts.len() {
                    let mesh = self.mesh(object, part, &[0]);
                    let program = self.program(projector.depth_pass_program(world));
                    steps.push(Step::Draw { mesh, program, state: projector_depth_state(1.5, 2.0), texturing: None });
                }
            }
            self.scene.steps.push(Step::Offscreen(OffscreenPass {
                framebuffer: depth_pass_framebuffer(size),
                steps,
                texture: map,
                face: 0,
                depth: true,
            }));
            map
        });
        self.scene.steps.push(Step::Pass("projector".to_string()));
        let i = *def.intensity.get_ref();
        let lamp = projector.spot_light(view.eye_from_world, [i, i, i, 1.0], 4.0, 1.0);
        let modulate = TexEnv { mode: TexEnvMode::Modulate, ..Default::default() };
        for &object in objects {
            let world = self.world_from_object(object);
            for part in 0..self.res.objects[object].parts.len() {
                let shading = self.shading(&self.res.objects[object].parts[part].material);
                if !shading.lit {
                    continue;
                }
                let mesh = self.mesh(object, part, &[0]);
                let mat = shading.material;
                let program = projector.pass_program(
                    view.eye_from_world,
                    world,
                    view.clip_from_eye,
                    lamp,
                    mat.diffuse,
                    mat.specular,
                    mat.shininess,
                    shadow.is_some(),
                );
                let program = self.program(program);
                let unit = |texture, sampler| {
                    Some(SceneTextureUnit { texture, sampler, env: modulate, shader: TextureShader::Standard })
                };
                let mut units = vec![None; GATE_UNIT + 1];
                units[SLIDE_UNIT] = unit(slide, slide_sampler);
                units[GATE_UNIT] = unit(gate, gate_sampler());
                if let Some(map) = shadow {
                    units.resize(SHADOW_UNIT + 1, None);
                    units[SHADOW_UNIT] = unit(map, projector_shadow_sampler());
                }
                let cull = if shading.two_sided { CullMode::None } else { CullMode::Back };
                self.scene.steps.push(Step::Draw {
                    mesh,
                    program,
                    state: RenderState { cull, ..projector_pass_state() },
                    texturing: Some(SceneTexturing { units, ..Default::default() }),
                });
            }
        }
    }
}
