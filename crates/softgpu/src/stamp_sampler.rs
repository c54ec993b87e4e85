//! A texture and its sampler state checked once for many stamp lookups with implicit LOD (a
//! fragment program's `texture2D` or `textureCube`): what `sampler::sample` works out per call
//! before any lane — completeness, the stamp kernel's coverage, the level set-up — is done when
//! the `StampSampler` is made, from a texture that cannot change under it.

use std::sync::Arc;

use crate::fragment::Lanes;
use crate::sampler::{is_complete, LevelSetup, LodSource, SampleRequest, SamplerState};
use crate::texture::Texture;

/// A shared texture bound to a sampler state for lookups with implicit LOD and no unit bias.
/// Every lookup gives the bits of [`crate::sampler::sample`] (and of
/// [`crate::sampler::sample_with_helpers`]) on the same texture, sampler and stamp.
#[derive(Debug, Clone)]
pub struct StampSampler {
    texture: Arc<Texture>,
    sampler: SamplerState,
    /// The level set-up and whether the pair filters in fixed point, where the packed stamp
    /// kernel covers the pair.
    kernel: Option<(LevelSetup, bool)>,
}

impl StampSampler {
    /// Binds `texture` to `sampler`.
    pub fn new(texture: Arc<Texture>, sampler: SamplerState) -> Self {
        let covered = is_complete(&texture, &sampler)
            && !texture.format().is_depth()
            && crate::sampler_stamp::implicit_covers(&texture, &sampler);
        let kernel = covered.then(|| {
            // The set-up reads the request's unit bias only (0 here).
            let coords = [[0.0; crate::STAMP_LANES]; 3];
            let request = SampleRequest { coords: &coords, lanes: 0, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
            (LevelSetup::of(&texture, &sampler, &request), crate::sampler_fixed::applies(&texture, &sampler))
        });
        StampSampler { texture, sampler, kernel }
    }

    /// The texture.
    pub fn texture(&self) -> &Arc<Texture> {
        &self.texture
    }

    /// The sampler state.
    pub fn sampler(&self) -> &SamplerState {
        &self.sampler
    }

    /// [`crate::sampler::sample`] of the `lanes` at `coords` (s, t, r, or the direction of a cube
    /// map) with implicit LOD; adds the texels read to `fetches`.
    #[inline]
    pub fn sample(&self, coords: &[Lanes; 3], lanes: u16, fetches: &mut u64) -> [Lanes; 4] {
        self.sample_with_helpers(coords, lanes, 0, fetches)
    }

    /// [`crate::sampler::sample_with_helpers`]: the `lanes` and the `helpers` lanes (whose
    /// texels only feed later quad derivatives) in one lookup, counting the texel reads of
    /// `lanes` only.
    #[inline]
    pub fn sample_with_helpers(&self, coords: &[Lanes; 3], lanes: u16, helpers: u16, fetches: &mut u64) -> [Lanes; 4] {
        let helpers = helpers & !lanes;
        let request = SampleRequest { coords, lanes, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        if let Some((setup, fixed)) = &self.kernel {
            let all = SampleRequest { lanes: lanes | helpers, ..request };
            if let Some(out) = crate::sampler_stamp::implicit_checked(
                &self.texture,
                &self.sampler,
                &all,
                setup,
                *fixed,
                lanes,
                fetches,
            ) {
                return out;
            }
        }
        crate::sampler::sample_with_helpers(&self.texture, &self.sampler, &request, helpers, fetches)
    }

    /// [`StampSampler::sample`] as packed RGBA8 words (byte c of a lane's word is channel c as
    /// k / 255, inactive lanes 0; for [`crate::FragmentOutput::color_words`]) where the texture
    /// filters in fixed point in the packed kernel; None (nothing added to `fetches`) where the
    /// lookup must go through [`StampSampler::sample`].
    #[inline]
    pub fn sample_words(
        &self,
        coords: &[Lanes; 3],
        lanes: u16,
        fetches: &mut u64,
    ) -> Option<[u32; crate::STAMP_LANES]> {
        let (setup, true) = self.kernel.as_ref()? else {
            return None;
        };
        let request = SampleRequest { coords, lanes, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
        crate::sampler_stamp::implicit_checked(&self.texture, &self.sampler, &request, setup, true, lanes, fetches)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::{sample, sample_with_helpers, MagFilter, MinFilter, WrapMode};
    use crate::texture::{TextureFormat, TextureTarget};
    use crate::STAMP_LANES as N;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A texture of random texels: 2D or cube, `w × h`, mipmapped or with level 0 only (then
    /// incomplete under a mipmap filter).
    fn random_texture(rng: &mut ChaCha8Rng, cube: bool, format: TextureFormat, mipmaps: bool) -> Texture {
        let target = if cube { TextureTarget::Cube } else { TextureTarget::D2 };
        let (w, h) = if cube { (16, 16) } else { ([4u32, 32][rng.gen_range(0..2)], [8u32, 64][rng.gen_range(0..2)]) };
        let mut texture = Texture::new(target, format, w, h, 1).unwrap();
        for face in 0..if cube { 6 } else { 1 } {
            let texels: Vec<[f32; 4]> = (0..w * h).map(|_| [rng.gen(), rng.gen(), rng.gen(), rng.gen()]).collect();
            texture.upload_face(face, 0, &texels).unwrap();
        }
        if mipmaps {
            texture.generate_mipmaps(false);
        }
        texture
    }

    fn bits(lanes: &[Lanes; 4]) -> Vec<u32> {
        lanes.iter().flat_map(|c| c.iter().map(|v| v.to_bits())).collect()
    }

    #[test]
    fn lookups_give_the_bits_and_counts_of_sample() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let formats = [TextureFormat::Rgba8, TextureFormat::LuminanceAlpha8, TextureFormat::Rgba32F];
        let (mut kernel, mut general) = (0, 0);
        for round in 0..300 {
            let cube = rng.gen_bool(0.4);
            let format = formats[rng.gen_range(0..formats.len())];
            let mipmaps = rng.gen_bool(0.9);
            let texture = Arc::new(random_texture(&mut rng, cube, format, mipmaps));
            let pick = |rng: &mut ChaCha8Rng, n: usize| rng.gen_range(0..n);
            let sampler = SamplerState {
                min_filter: [MinFilter::LinearMipmapLinear, MinFilter::NearestMipmapLinear, MinFilter::Linear]
                    [pick(&mut rng, 3)],
                mag_filter: [MagFilter::Linear, MagFilter::Nearest][pick(&mut rng, 2)],
                wrap_s: [WrapMode::Repeat, WrapMode::ClampToEdge, WrapMode::MirroredRepeat][pick(&mut rng, 3)],
                wrap_t: [WrapMode::Repeat, WrapMode::ClampToEdge][pick(&mut rng, 2)],
                lod_bias: [0.0, 0.6][pick(&mut rng, 2)],
                max_anisotropy: [1.0, 1.0, 1.0, 4.0][pick(&mut rng, 4)],
                seamless_cube: rng.gen_bool(0.2),
                ..Default::default()
            };
            let bound = StampSampler::new(texture.clone(), sampler);
            if bound.kernel.is_some() {
                kernel += 1;
            } else {
                general += 1;
            }
            for _ in 0..6 {
                // (s, t, r) on a random plane over the stamp, magnified to minified, with a NaN or
                // huge lane now and then (those take the general path).
                let scale = [0.01f32, 0.1, 1.0, 4.0][pick(&mut rng, 4)];
                let mut coords = crate::sampler_stamp::random_stamp_coords(&mut rng, scale);
                if rng.gen_bool(0.1) {
                    coords[pick(&mut rng, 3)][pick(&mut rng, N)] = [f32::NAN, 1e30][pick(&mut rng, 2)];
                }
                let lanes: u16 = [u16::MAX, 0, rng.gen()][pick(&mut rng, 3)];
                let helpers: u16 = [0, rng.gen()][pick(&mut rng, 2)];
                let request = SampleRequest { coords: &coords, lanes, lod: LodSource::Implicit, unit_lod_bias: 0.0 };
                let (mut expected_fetches, mut fetches) = (0, 0);
                let expected = sample_with_helpers(&texture, &sampler, &request, helpers, &mut expected_fetches);
                let got = bound.sample_with_helpers(&coords, lanes, helpers, &mut fetches);
                assert_eq!(bits(&got), bits(&expected), "round {round}: {sampler:?}");
                assert_eq!(fetches, expected_fetches, "round {round}");
                let (mut expected_fetches, mut fetches) = (0, 0);
                let expected = sample(&texture, &sampler, &request, &mut expected_fetches);
                let got = bound.sample(&coords, lanes, &mut fetches);
                assert_eq!(bits(&got), bits(&expected), "round {round}: {sampler:?}");
                assert_eq!(fetches, expected_fetches, "round {round}");
            }
        }
        // Both ways were taken.
        assert!(kernel > 50 && general > 50, "kernel {kernel}, general {general}");
    }
}
