//! The viewer's texture-filter override: one minification/magnification filter (and anisotropy)
//! forced on every fixed-function texture unit of a scene's main pass, to compare filters on any
//! textured scene. Depth-compare units (shadow maps) and Rust fragment programs keep their own.

use softgpu::{MagFilter, MinFilter};
use softgpu_scene::{Scene, Step};

/// A filter mode of the M key (the viewer's state holds `None` for the scene's own filters).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterMode {
    /// Name for the HUD.
    pub name: &'static str,
    /// TEXTURE_MIN_FILTER.
    pub min: MinFilter,
    /// TEXTURE_MAG_FILTER.
    pub mag: MagFilter,
    /// TEXTURE_MAX_ANISOTROPY_EXT.
    pub anisotropy: f32,
}

/// The modes, in the order the key cycles them (after the scene's own).
pub const FILTER_MODES: &[FilterMode] = &[
    FilterMode { name: "NEAREST", min: MinFilter::Nearest, mag: MagFilter::Nearest, anisotropy: 1.0 },
    FilterMode { name: "LINEAR", min: MinFilter::Linear, mag: MagFilter::Linear, anisotropy: 1.0 },
    FilterMode {
        name: "NEAREST_MIPMAP_NEAREST",
        min: MinFilter::NearestMipmapNearest,
        mag: MagFilter::Nearest,
        anisotropy: 1.0,
    },
    FilterMode { name: "TRILINEAR", min: MinFilter::LinearMipmapLinear, mag: MagFilter::Linear, anisotropy: 1.0 },
    FilterMode { name: "ANISO 16X", min: MinFilter::LinearMipmapLinear, mag: MagFilter::Linear, anisotropy: 16.0 },
];

/// Sets `mode` on every main-pass fixed-function unit of `scene` that does not compare depth;
/// returns how many units it set.
pub fn force_filter(scene: &mut Scene, mode: FilterMode) -> usize {
    let mut count = 0;
    for step in &mut scene.steps {
        if let Step::Draw { texturing: Some(texturing), .. } = step {
            for unit in texturing.units.iter_mut().flatten() {
                if unit.sampler.compare.is_none() {
                    unit.sampler.min_filter = mode.min;
                    unit.sampler.mag_filter = mode.mag;
                    unit.sampler.max_anisotropy = mode.anisotropy;
                    count += 1;
                }
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    fn units(scene: &Scene) -> Vec<softgpu::SamplerState> {
        scene
            .steps
            .iter()
            .filter_map(|s| match s {
                Step::Draw { texturing: Some(t), .. } => Some(t.units.iter().flatten().map(|u| u.sampler)),
                _ => None,
            })
            .flatten()
            .collect()
    }

    #[test]
    fn every_plain_unit_takes_the_mode_and_depth_compares_keep_theirs() {
        let mut scene = softgpu_scene::builtin::builtin("mip-filters", Some((96, 86))).expect("a built-in");
        let nearest = FILTER_MODES[0];
        let count = force_filter(&mut scene, nearest);
        assert!(count > 0 && count == units(&scene).len());
        assert!(units(&scene).iter().all(|s| s.min_filter == MinFilter::Nearest && s.mag_filter == MagFilter::Nearest));

        let mut shadowed = softgpu_scene::builtin::builtin("sm-williams", Some((96, 54))).expect("a built-in");
        let before: Vec<_> = units(&shadowed).into_iter().filter(|s| s.compare.is_some()).collect();
        assert!(!before.is_empty(), "sm-williams compares depth in a unit");
        force_filter(&mut shadowed, nearest);
        let after: Vec<_> = units(&shadowed).into_iter().filter(|s| s.compare.is_some()).collect();
        assert_eq!(before, after);
    }
}
