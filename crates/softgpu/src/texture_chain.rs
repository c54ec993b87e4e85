//! The fixed-function texture stage of draws whose every unit filters a unorm8 texture in fixed
//! point (standard coordinates, REPLACE, MODULATE or COMBINE without crossbar sources, no colour
//! sum, fog or register combiners): each unit's texels come from the sampler's packed kernel as
//! RGBA8 words and the environments run over one colour kept in place, inlined into the back end's
//! instruction-set builds. The same operations in the same order as [`crate::texturing::shade`].

use crate::fragment::{Lanes, STAMP_LANES};
use crate::sampler::{is_complete, LevelSetup, LodSource, SampleRequest, SamplerState};
use crate::sampler_stamp::StampLanes;
use crate::texenv::{ResolvedEnv, StampColor, TexEnv};
use crate::texture::{BaseFormat, Texture, TextureTarget};
use crate::texturing::{EnvPrecision, TextureShader, TextureStages, MAX_TEXTURE_UNITS, TEXCOORD_VARYINGS};

/// One enabled unit of a chain, with what the draw fixes about its lookups.
#[derive(Clone, Copy, Debug)]
struct ChainUnit<'a> {
    /// The unit's number (its coordinates' varyings, its fetch counter).
    index: usize,
    texture: &'a Texture,
    sampler: SamplerState,
    env: TexEnv,
    /// `env` resolved for `base` once for the draw.
    resolved: ResolvedEnv,
    base: BaseFormat,
    /// Cube maps read (s, t, r) as interpolated (they ignore q).
    cube: bool,
    /// The sampler's set-up of the unit's lookups (levels, base size, bias), the same every stamp.
    setup: LevelSetup,
    /// An earlier unit whose λ is the same function of the coordinates (same target, base size,
    /// bias and LOD clamps): where the two units' coordinates have the same bits in a stamp, this
    /// unit reuses its faces, face coordinates and λ.
    shares: Option<usize>,
    /// A later unit may reuse this unit's stamp set-up.
    shared: bool,
    /// The next enabled unit, when its lookups are this unit's on another texture of the same
    /// packed layout (same λ function, level range, filters and wraps): where the two units'
    /// coordinates have the same bits in a stamp, both textures are looked up at once.
    pair: Option<usize>,
}

/// The chain kernel of a draw's texture stage, chosen once per draw.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PackedChainKernel<'a> {
    stages: &'a TextureStages<'a>,
    units: [Option<ChainUnit<'a>>; MAX_TEXTURE_UNITS],
}

impl<'a> PackedChainKernel<'a> {
    /// The kernel for `stages`, when it covers them: no register combiners, colour sum or fog, f32
    /// environments, at least one unit, and every enabled unit complete with standard
    /// coordinates, a texture the packed kernel samples in fixed point and an environment
    /// [`crate::texenv::apply_plain`] covers.
    pub fn select(stages: &'a TextureStages<'a>) -> Option<Self> {
        let plain = stages.register_combiners.is_none()
            && stages.fog.is_none()
            && !stages.color_sum
            && stages.precision == EnvPrecision::Float
            && stages.units.len() <= MAX_TEXTURE_UNITS
            && stages.units.iter().any(Option::is_some);
        if !plain {
            return None;
        }
        let mut units = [None; MAX_TEXTURE_UNITS];
        for (index, unit) in stages.units.iter().enumerate() {
            let Some(unit) = unit else { continue };
            let (texture, sampler) = (unit.texture, &unit.sampler);
            let packed = texture.packed();
            let covered = unit.shader == TextureShader::Standard
                && is_complete(texture, sampler)
                && !texture.format().is_depth()
                && crate::sampler_fixed::applies(texture, sampler)
                && crate::sampler_stamp::covers(texture, sampler)
                && packed.complete
                && packed.words.len() <= i32::MAX as usize
                && crate::texenv::plain(&unit.env);
            if !covered {
                return None;
            }
            let no_coords = [[0.0f32; STAMP_LANES]; 3];
            let request = SampleRequest {
                coords: &no_coords,
                lanes: 0,
                lod: LodSource::Implicit,
                unit_lod_bias: unit.env.lod_bias,
            };
            units[index] = Some(ChainUnit {
                index,
                texture,
                sampler: *sampler,
                env: unit.env,
                resolved: ResolvedEnv::of(&unit.env, texture.format().base()),
                base: texture.format().base(),
                cube: texture.target() == TextureTarget::Cube,
                setup: LevelSetup::of(texture, sampler, &request),
                shares: None,
                shared: false,
                pair: None,
            });
        }
        for index in 0..MAX_TEXTURE_UNITS {
            let Some(unit) = units[index] else { continue };
            let earlier = units[..index].iter().flatten().find(|other| same_lambda(&unit, other)).map(|o| o.index);
            if let Some(earlier) = earlier {
                units[index] = Some(ChainUnit { shares: Some(earlier), ..unit });
                units[earlier] = units[earlier].map(|other| ChainUnit { shared: true, ..other });
            }
        }
        for index in 0..MAX_TEXTURE_UNITS {
            let Some(unit) = units[index] else { continue };
            let next = units[index + 1..].iter().flatten().next();
            if let Some(next) = next.filter(|next| same_lookups(&unit, next)) {
                units[index] = Some(ChainUnit { pair: Some(next.index), ..unit });
            }
        }
        Some(PackedChainKernel { stages, units })
    }

    /// [`crate::texturing::shade`] of the stages this kernel was selected for, into `out`; adds
    /// each unit's texel reads to `fetches[unit]` (as long as the stage has units). A stamp the
    /// packed kernel does not take in some unit (NaN or huge coordinates) runs the general stage.
    #[inline(always)]
    pub fn shade(&self, varyings: &[Lanes], lanes: u16, fetches: &mut [u64], out: &mut StampColor) {
        let mut counts = [0u64; MAX_TEXTURE_UNITS];
        let mut stamp_lanes: [Option<StampLanes>; MAX_TEXTURE_UNITS] = [None; MAX_TEXTURE_UNITS];
        // The next unit's texels, looked up with this unit's (`ChainUnit::pair`).
        let mut paired_words: Option<[u32; STAMP_LANES]> = None;
        let primary: &StampColor = varyings[..4].try_into().expect("the primary colour");
        let mut color = *primary;
        for unit in self.units.iter().flatten() {
            let words = match paired_words.take() {
                Some(words) => words,
                None => {
                    let Some(stamp) = self.stamp_lanes(unit, varyings, lanes, &stamp_lanes) else {
                        // Nothing counted yet: the general stage samples and counts every unit.
                        let mut dependent = 0;
                        *out = crate::texturing::shade(self.stages, varyings, lanes, fetches, &mut dependent);
                        return;
                    };
                    if unit.shared {
                        stamp_lanes[unit.index] = Some(stamp);
                    }
                    let (texture, sampler, setup) = (unit.texture, &unit.sampler, &unit.setup);
                    // Plain matches rather than `Option` combinators, whose closures may stay out
                    // of line in baseline code.
                    let next = match unit.pair {
                        Some(next) if same_coordinates(varyings, unit.index, next, unit.cube) => self.units[next],
                        _ => None,
                    };
                    match next {
                        Some(next) => {
                            let textures = [texture, next.texture];
                            let ([words, next_words], count) =
                                crate::sampler_stamp::sample_lanes_words_pair(textures, sampler, &stamp, lanes, setup);
                            counts[unit.index] += count;
                            counts[next.index] += count;
                            if next.shared {
                                // The same coordinates and λ function: the same set-up.
                                stamp_lanes[next.index] = Some(stamp);
                            }
                            paired_words = Some(next_words);
                            words
                        }
                        None => crate::sampler_stamp::sample_lanes_words(
                            texture,
                            sampler,
                            &stamp,
                            lanes,
                            setup,
                            &mut counts[unit.index],
                        ),
                    }
                }
            };
            let texel = crate::sampler_stamp::word_channels(&words);
            color = unit.resolved.apply(&unit.env, &texel, unit.base, &color, primary);
        }
        for (f, c) in fetches.iter_mut().zip(counts) {
            *f += c;
        }
        *out = color;
    }

    /// `unit`'s stamp set-up: the earlier unit's where the coordinates are the same bits (then
    /// the faces, face coordinates and λ are too), else its own; None where the packed kernel
    /// does not take the stamp.
    #[inline(always)]
    fn stamp_lanes(
        &self,
        unit: &ChainUnit<'_>,
        varyings: &[Lanes],
        lanes: u16,
        stamp_lanes: &[Option<StampLanes>; MAX_TEXTURE_UNITS],
    ) -> Option<StampLanes> {
        let reused = match unit.shares {
            Some(earlier) if same_coordinates(varyings, earlier, unit.index, unit.cube) => stamp_lanes[earlier],
            _ => None,
        };
        if reused.is_some() {
            return reused;
        }
        let v = TEXCOORD_VARYINGS + 4 * unit.index;
        let projected;
        let coords: &[Lanes; 3] = if unit.cube {
            // Cube maps ignore q (3.8.6): the direction is (s, t, r) as interpolated.
            varyings[v..v + 3].try_into().expect("a unit's coordinates")
        } else {
            projected = crate::texturing::unit_projected_coords(&varyings[v..v + 4]);
            &projected
        };
        let request = SampleRequest { coords, lanes, lod: LodSource::Implicit, unit_lod_bias: unit.env.lod_bias };
        crate::sampler_stamp::stamp_lanes(unit.texture, &unit.sampler, &request, &unit.setup)
    }
}

/// Whether `b`'s λ is the same function of the coordinates as `a`'s: same target, base size,
/// bias and LOD clamps.
fn same_lambda(a: &ChainUnit<'_>, b: &ChainUnit<'_>) -> bool {
    let (sa, sb) = (&a.setup, &b.setup);
    a.cube == b.cube
        && sa.lod == sb.lod
        && sa.dims[..2] == sb.dims[..2]
        && sa.bias.to_bits() == sb.bias.to_bits()
        && a.sampler.min_lod.to_bits() == b.sampler.min_lod.to_bits()
        && a.sampler.max_lod.to_bits() == b.sampler.max_lod.to_bits()
}

/// Whether `b`'s lookups of the same coordinates read the texels `a`'s read at the same indices
/// with the same weights: the same λ function, level range, switch point, filters and wraps, and
/// textures of the same packed layout.
fn same_lookups(a: &ChainUnit<'_>, b: &ChainUnit<'_>) -> bool {
    let (sa, sb) = (&a.setup, &b.setup);
    let (pa, pb) = (&a.sampler, &b.sampler);
    same_lambda(a, b)
        && (sa.base, sa.top, sa.c.to_bits()) == (sb.base, sb.top, sb.c.to_bits())
        && (pa.min_filter, pa.mag_filter, pa.wrap_s, pa.wrap_t) == (pb.min_filter, pb.mag_filter, pb.wrap_s, pb.wrap_t)
        && crate::sampler_stamp::same_packed_layout(a.texture, b.texture)
}

/// Whether units `a` and `b` have the same coordinates in every lane, bit for bit: (s, t, q) for
/// 2D textures (whose projected (s, t) are then the same), (s, t, r) for cube maps.
#[inline(always)]
fn same_coordinates(varyings: &[Lanes], a: usize, b: usize, cube: bool) -> bool {
    let (va, vb) = (TEXCOORD_VARYINGS + 4 * a, TEXCOORD_VARYINGS + 4 * b);
    let third = if cube { 2 } else { 3 };
    // The differing bits of each row ORed together, then one test: per-lane equality flags
    // ANDed had compiled to mask-register shuffles (4 % of S3's back end).
    // No closure: it stayed out of line, in baseline code.
    let s = differing_bits(&varyings[va], &varyings[vb]);
    let t = differing_bits(&varyings[va + 1], &varyings[vb + 1]);
    let rq = differing_bits(&varyings[va + third], &varyings[vb + third]);
    s | t | rq == 0
}

/// The bits in which some lane of `x` differs from the same lane of `y`.
#[inline(always)]
fn differing_bits(x: &Lanes, y: &Lanes) -> u32 {
    let mut differ = [0u32; STAMP_LANES];
    for lane in 0..STAMP_LANES {
        differ[lane] = x[lane].to_bits() ^ y[lane].to_bits();
    }
    let mut any = 0;
    for d in differ {
        any |= d;
    }
    any
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampler::{MagFilter, MinFilter, WrapMode};
    use crate::texenv::{AlphaOperand, CombineFunction, CombineSource, CombineState, RgbOperand, TexEnvMode};
    use crate::texture::TextureFormat;
    use crate::texturing::TextureUnit;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn pick<T: Copy>(rng: &mut ChaCha8Rng, items: &[T]) -> T {
        items[rng.gen_range(0..items.len())]
    }

    /// A random unorm8 texture: 2D or cube (of the given target and size where `like` says),
    /// mipmapped or not, with a random filter and wraps (or `twin`'s sampler state, mipmapped
    /// where it needs mipmaps).
    fn random_texture(
        rng: &mut ChaCha8Rng,
        like: Option<(bool, u32, u32)>,
        twin: Option<&SamplerState>,
    ) -> (Texture, SamplerState) {
        let format = pick(
            rng,
            &[
                TextureFormat::Rgba8,
                TextureFormat::Rgb8,
                TextureFormat::Luminance8,
                TextureFormat::LuminanceAlpha8,
                TextureFormat::Alpha8,
                TextureFormat::Intensity8,
            ],
        );
        let cube = like.map_or_else(|| rng.gen_bool(0.3), |l| l.0);
        let (w, h) = match like {
            Some((_, w, h)) => (w, h),
            None if cube => {
                let n = pick(rng, &[4u32, 16]);
                (n, n)
            }
            None => (pick(rng, &[4u32, 16, 64]), pick(rng, &[4u32, 32])),
        };
        let target = if cube { TextureTarget::Cube } else { TextureTarget::D2 };
        let mut texture = Texture::new(target, format, w, h, 1).unwrap();
        for face in 0..if cube { 6 } else { 1 } {
            let texels: Vec<[f32; 4]> = (0..w * h).map(|_| [rng.gen(), rng.gen(), rng.gen(), rng.gen()]).collect();
            texture.upload_face(face, 0, &texels).unwrap();
        }
        let mipmapped = twin.map_or_else(|| rng.gen_bool(0.6), |twin| twin.min_filter.uses_mipmaps());
        if mipmapped {
            texture.generate_mipmaps(false);
        }
        if let Some(twin) = twin {
            return (texture, *twin);
        }
        let sampler = SamplerState {
            min_filter: if mipmapped {
                pick(
                    rng,
                    &[MinFilter::LinearMipmapLinear, MinFilter::NearestMipmapLinear, MinFilter::LinearMipmapNearest],
                )
            } else {
                pick(rng, &[MinFilter::Linear, MinFilter::Nearest])
            },
            mag_filter: pick(rng, &[MagFilter::Linear, MagFilter::Nearest]),
            wrap_s: pick(rng, &[WrapMode::Repeat, WrapMode::ClampToEdge]),
            wrap_t: pick(rng, &[WrapMode::Repeat, WrapMode::ClampToEdge]),
            ..Default::default()
        };
        (texture, sampler)
    }

    fn random_env(rng: &mut ChaCha8Rng) -> TexEnv {
        use CombineFunction::*;
        let sources =
            [CombineSource::Texture, CombineSource::Previous, CombineSource::Constant, CombineSource::PrimaryColor];
        let rgb_operands =
            [RgbOperand::SrcColor, RgbOperand::OneMinusSrcColor, RgbOperand::SrcAlpha, RgbOperand::OneMinusSrcAlpha];
        let alpha_operands = [AlphaOperand::SrcAlpha, AlphaOperand::OneMinusSrcAlpha];
        let combine = CombineState {
            rgb: pick(rng, &[Replace, Modulate, Add, AddSigned, Interpolate, Subtract, Dot3Rgb, Dot3Rgba]),
            alpha: pick(rng, &[Replace, Modulate, Add, AddSigned, Interpolate, Subtract]),
            rgb_sources: [pick(rng, &sources), pick(rng, &sources), pick(rng, &sources)],
            rgb_operands: [pick(rng, &rgb_operands), pick(rng, &rgb_operands), pick(rng, &rgb_operands)],
            alpha_sources: [pick(rng, &sources), pick(rng, &sources), pick(rng, &sources)],
            alpha_operands: [pick(rng, &alpha_operands), pick(rng, &alpha_operands), pick(rng, &alpha_operands)],
            rgb_scale: pick(rng, &[1.0, 2.0, 4.0]),
            alpha_scale: pick(rng, &[1.0, 2.0, 4.0]),
        };
        let mode = pick(rng, &[TexEnvMode::Replace, TexEnvMode::Modulate, TexEnvMode::Combine(combine)]);
        TexEnv { mode, color: [rng.gen(), rng.gen(), rng.gen(), rng.gen()], lod_bias: pick(rng, &[0.0, 0.7, -1.5]) }
    }

    #[test]
    // Lane loops index several per-lane arrays at once.
    #[allow(clippy::needless_range_loop)]
    fn the_chain_gives_the_general_stages_bits_and_counts() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let (mut chained, mut stamps, mut sharing, mut pairing) = (0, 0, 0, 0);
        for round in 0..300 {
            // Half the rounds: every texture of one target and size, and units reading the same
            // coordinates with one bias (as S3's units 1 and 2), so that later units reuse the
            // first one's set-up.
            let alike = rng.gen_bool(0.5);
            let first = random_texture(&mut rng, None, None);
            let level = first.0.level(0, 0);
            let like = (first.0.target() == TextureTarget::Cube, level.width, level.height);
            let first_sampler = first.1;
            let mut textures = vec![first];
            for _ in 1..3 {
                // Now and then the first texture's sampler state too, so that units pair.
                let twin = (alike && rng.gen_bool(0.5)).then_some(&first_sampler);
                let texture = random_texture(&mut rng, alike.then_some(like), twin);
                textures.push(texture);
            }
            let count = rng.gen_range(1..=3);
            // Now and then a disabled unit between enabled ones.
            let units: Vec<Option<TextureUnit<'_>>> = (0..count)
                .map(|i| {
                    (i == 0 || rng.gen_bool(0.85)).then(|| {
                        let (texture, sampler) = &textures[i];
                        let mut env = random_env(&mut rng);
                        if alike {
                            env.lod_bias = 0.0;
                        }
                        TextureUnit { texture, sampler: *sampler, env, shader: TextureShader::Standard }
                    })
                })
                .collect();
            let stages = TextureStages { units, ..Default::default() };
            let kernel = PackedChainKernel::select(&stages).expect("every unit is plain and packed");
            sharing += usize::from(kernel.units.iter().flatten().any(|u| u.shares.is_some()));
            pairing += usize::from(kernel.units.iter().flatten().any(|u| u.pair.is_some()));
            for _ in 0..8 {
                // Random colours; per unit (s, t, r) on a random plane over the stamp (magnified to
                // minified), some lanes with q != 1, now and then a NaN lane.
                let mut v = vec![[0.0f32; STAMP_LANES]; stages.varyings_read()];
                for lane in 0..STAMP_LANES {
                    for k in 0..4 {
                        v[k][lane] = rng.gen();
                    }
                }
                for unit in 0..count {
                    let base = TEXCOORD_VARYINGS + 4 * unit;
                    let scale = pick(&mut rng, &[0.01f32, 0.1, 1.0]);
                    let origin: [f32; 3] =
                        [rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0)];
                    let slope: [[f32; 2]; 3] =
                        std::array::from_fn(|_| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)]);
                    for lane in 0..STAMP_LANES {
                        let (x, y) = (crate::backend::LANE_X[lane], crate::backend::LANE_Y[lane]);
                        for k in 0..3 {
                            v[base + k][lane] = origin[k] + scale * (slope[k][0] * x + slope[k][1] * y);
                        }
                        v[base + 3][lane] = if rng.gen_bool(0.9) { 1.0 } else { rng.gen_range(0.5..2.0) };
                    }
                    if alike && unit > 0 && rng.gen_bool(0.8) {
                        // The same bits as unit 0's coordinates.
                        let (from, to) = v.split_at_mut(base);
                        to[..4].copy_from_slice(&from[TEXCOORD_VARYINGS..TEXCOORD_VARYINGS + 4]);
                    }
                    if rng.gen_bool(0.02) {
                        v[base][rng.gen_range(0..STAMP_LANES)] = f32::NAN;
                    }
                }
                let lanes: u16 = if rng.gen_bool(0.5) { u16::MAX } else { rng.gen::<u16>().max(1) };
                let (mut fetches, mut expected_fetches) = (vec![0u64; count], vec![0u64; count]);
                let mut got = [[0.0f32; STAMP_LANES]; 4];
                kernel.shade(&v, lanes, &mut fetches, &mut got);
                let expected = crate::texturing::shade(&stages, &v, lanes, &mut expected_fetches, &mut 0);
                stamps += 1;
                chained += usize::from(fetches.iter().sum::<u64>() > 0);
                assert_eq!(fetches, expected_fetches, "round {round}");
                for ch in 0..4 {
                    for lane in (0..STAMP_LANES).filter(|l| lanes & (1 << l) != 0) {
                        assert_eq!(
                            got[ch][lane].to_bits(),
                            expected[ch][lane].to_bits(),
                            "round {round} channel {ch} lane {lane}: {stages:?}"
                        );
                    }
                }
            }
        }
        assert!(chained > stamps / 2, "{chained} of {stamps}");
        assert!(sharing > 60, "{sharing} rounds reuse a set-up");
        assert!(pairing > 25, "{pairing} rounds look two units up at once");
    }

    #[test]
    fn other_stages_are_not_chained() {
        let texture = Texture::from_rgba_2d(TextureFormat::Rgba8, 4, 4, &[[0.5; 4]; 16]).unwrap();
        let float = Texture::from_rgba_2d(TextureFormat::Rgba32F, 4, 4, &[[0.5; 4]; 16]).unwrap();
        let unit = |texture, mode| {
            Some(TextureUnit {
                texture,
                sampler: SamplerState { min_filter: MinFilter::Linear, ..Default::default() },
                env: TexEnv { mode, ..Default::default() },
                shader: TextureShader::Standard,
            })
        };
        let two = |a, b| TextureStages { units: vec![a, b], ..Default::default() };
        assert!(PackedChainKernel::select(&two(
            unit(&texture, TexEnvMode::Modulate),
            unit(&texture, TexEnvMode::Replace)
        ))
        .is_some());
        // f32 textures, DECAL, crossbar sources, fog and the colour sum stay on the general stage.
        assert!(PackedChainKernel::select(&two(
            unit(&texture, TexEnvMode::Modulate),
            unit(&float, TexEnvMode::Replace)
        ))
        .is_none());
        assert!(PackedChainKernel::select(&two(
            unit(&texture, TexEnvMode::Decal),
            unit(&texture, TexEnvMode::Replace)
        ))
        .is_none());
        let crossbar = CombineState { rgb_sources: [CombineSource::TextureUnit(0); 3], ..Default::default() };
        let stages = two(unit(&texture, TexEnvMode::Modulate), unit(&texture, TexEnvMode::Combine(crossbar)));
        assert!(PackedChainKernel::select(&stages).is_none());
        let summed = TextureStages { color_sum: true, ..two(unit(&texture, TexEnvMode::Modulate), None) };
        assert!(PackedChainKernel::select(&summed).is_none());
        assert!(PackedChainKernel::select(&two(None, None)).is_none());
    }
}
