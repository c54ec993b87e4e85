//! Render state as plain data, with the semantics of OpenGL 2.1 (sections 3.5, 4.1, 4.2).
//!
//! Every type here is `Copy` data with public fields and a `Default` that matches GL's initial
//! state. Nothing in this module renders; the pipeline reads these values.

macro_rules! plain_data {
    ($($item:item)*) => {
        $(
            #[derive(Clone, Copy, Debug, PartialEq)]
            #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
            #[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
            $item
        )*
    };
}

macro_rules! plain_enum {
    ($($item:item)*) => {
        $(
            #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
            #[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
            #[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
            $item
        )*
    };
}

plain_enum! {
    /// A comparison `incoming FUNC stored` (depth test, 4.1.6), `(ref & mask) FUNC (stored & mask)`
    /// (stencil test, 4.1.5) or `alpha FUNC ref` (alpha test, 4.1.4).
    #[derive(Default)]
    pub enum CompareFunction {
        /// Never passes.
        Never,
        /// Passes when incoming < stored.
        #[default]
        Less,
        /// Passes when incoming == stored.
        Equal,
        /// Passes when incoming <= stored.
        LessEqual,
        /// Passes when incoming > stored.
        Greater,
        /// Passes when incoming != stored.
        NotEqual,
        /// Passes when incoming >= stored.
        GreaterEqual,
        /// Always passes.
        Always,
    }
}

impl CompareFunction {
    /// All eight functions, in GL's enum order (GL_NEVER .. GL_ALWAYS).
    pub const ALL: [CompareFunction; 8] = [
        CompareFunction::Never,
        CompareFunction::Less,
        CompareFunction::Equal,
        CompareFunction::LessEqual,
        CompareFunction::Greater,
        CompareFunction::NotEqual,
        CompareFunction::GreaterEqual,
        CompareFunction::Always,
    ];

    /// Evaluates `incoming FUNC stored` for any ordered type.
    #[inline(always)]
    pub fn test<T: PartialOrd>(self, incoming: T, stored: T) -> bool {
        match self {
            CompareFunction::Never => false,
            CompareFunction::Less => incoming < stored,
            CompareFunction::Equal => incoming == stored,
            CompareFunction::LessEqual => incoming <= stored,
            CompareFunction::Greater => incoming > stored,
            CompareFunction::NotEqual => incoming != stored,
            CompareFunction::GreaterEqual => incoming >= stored,
            CompareFunction::Always => true,
        }
    }
}

plain_enum! {
    /// What a stencil outcome does to the stored value (4.1.5, EXT_stencil_wrap).
    #[derive(Default)]
    pub enum StencilOperation {
        /// Keeps the stored value.
        #[default]
        Keep,
        /// Writes 0.
        Zero,
        /// Writes the reference value (clamped to the buffer's range).
        Replace,
        /// Adds 1, saturating at 2^s - 1.
        IncrementClamp,
        /// Subtracts 1, saturating at 0.
        DecrementClamp,
        /// Bitwise inverts the stored value within its s bits.
        Invert,
        /// Adds 1 modulo 2^s.
        IncrementWrap,
        /// Subtracts 1 modulo 2^s.
        DecrementWrap,
    }
}

impl StencilOperation {
    /// All eight operations.
    pub const ALL: [StencilOperation; 8] = [
        StencilOperation::Keep,
        StencilOperation::Zero,
        StencilOperation::Replace,
        StencilOperation::IncrementClamp,
        StencilOperation::DecrementClamp,
        StencilOperation::Invert,
        StencilOperation::IncrementWrap,
        StencilOperation::DecrementWrap,
    ];
}

plain_data! {
    /// The stencil state of one face (4.1.5): `glStencilFuncSeparate`, `glStencilOpSeparate`,
    /// `glStencilMaskSeparate`.
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct StencilFaceState {
        /// The test: `(reference & read_mask) compare (stored & read_mask)`.
        pub compare: CompareFunction,
        /// The reference value; clamped to [0, 2^s - 1] when used.
        pub reference: u32,
        /// Mask applied to both sides of the comparison.
        pub read_mask: u32,
        /// Mask of the bits that operations may write (4.2.2).
        pub write_mask: u32,
        /// Operation when the stencil test fails.
        pub fail_op: StencilOperation,
        /// Operation when the stencil test passes and the depth test fails.
        pub depth_fail_op: StencilOperation,
        /// Operation when both tests pass (or depth testing is off).
        pub pass_op: StencilOperation,
    }
}

impl Default for StencilFaceState {
    fn default() -> Self {
        StencilFaceState {
            compare: CompareFunction::Always,
            reference: 0,
            read_mask: u32::MAX,
            write_mask: u32::MAX,
            fail_op: StencilOperation::Keep,
            depth_fail_op: StencilOperation::Keep,
            pass_op: StencilOperation::Keep,
        }
    }
}

plain_data! {
    /// The stencil stage: enable plus separate front and back state (GL 2.0 separate stencil,
    /// EXT_stencil_two_side). Back-facing polygons use `back`.
    #[derive(Default)]
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct StencilState {
        /// GL_STENCIL_TEST.
        pub enabled: bool,
        /// State for front-facing primitives.
        pub front: StencilFaceState,
        /// State for back-facing polygons.
        pub back: StencilFaceState,
    }
}

impl StencilState {
    /// Both faces share one state, as with plain `glStencilFunc`/`glStencilOp`.
    pub fn both(face: StencilFaceState) -> Self {
        StencilState { enabled: true, front: face, back: face }
    }
}

plain_data! {
    /// The depth test (4.1.6).
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct DepthState {
        /// GL_DEPTH_TEST.
        pub test_enabled: bool,
        /// The comparison, incoming against stored.
        pub compare: CompareFunction,
        /// glDepthMask.
        pub write_enabled: bool,
    }
}

impl Default for DepthState {
    fn default() -> Self {
        DepthState { test_enabled: false, compare: CompareFunction::Less, write_enabled: true }
    }
}

plain_enum! {
    /// Source and destination blend factors (Table 4.2).
    pub enum BlendFactor {
        /// (0, 0, 0, 0)
        Zero,
        /// (1, 1, 1, 1)
        One,
        /// (Rs, Gs, Bs, As)
        SrcColor,
        /// 1 - (Rs, Gs, Bs, As)
        OneMinusSrcColor,
        /// (Rd, Gd, Bd, Ad)
        DstColor,
        /// 1 - (Rd, Gd, Bd, Ad)
        OneMinusDstColor,
        /// (As, As, As, As)
        SrcAlpha,
        /// 1 - As
        OneMinusSrcAlpha,
        /// (Ad, Ad, Ad, Ad)
        DstAlpha,
        /// 1 - Ad
        OneMinusDstAlpha,
        /// The constant colour (Rc, Gc, Bc, Ac).
        ConstantColor,
        /// 1 - constant colour.
        OneMinusConstantColor,
        /// (Ac, Ac, Ac, Ac)
        ConstantAlpha,
        /// 1 - Ac
        OneMinusConstantAlpha,
        /// (f, f, f, 1) with f = min(As, 1 - Ad); meaningful as a source factor.
        SrcAlphaSaturate,
    }
}

impl BlendFactor {
    /// All fifteen factors.
    pub const ALL: [BlendFactor; 15] = [
        BlendFactor::Zero,
        BlendFactor::One,
        BlendFactor::SrcColor,
        BlendFactor::OneMinusSrcColor,
        BlendFactor::DstColor,
        BlendFactor::OneMinusDstColor,
        BlendFactor::SrcAlpha,
        BlendFactor::OneMinusSrcAlpha,
        BlendFactor::DstAlpha,
        BlendFactor::OneMinusDstAlpha,
        BlendFactor::ConstantColor,
        BlendFactor::OneMinusConstantColor,
        BlendFactor::ConstantAlpha,
        BlendFactor::OneMinusConstantAlpha,
        BlendFactor::SrcAlphaSaturate,
    ];

    /// True when the factor reads the destination colour.
    #[must_use]
    pub fn uses_destination(self) -> bool {
        matches!(
            self,
            BlendFactor::DstColor
                | BlendFactor::OneMinusDstColor
                | BlendFactor::DstAlpha
                | BlendFactor::OneMinusDstAlpha
                | BlendFactor::SrcAlphaSaturate
        )
    }
}

plain_enum! {
    /// Blend equations (4.1.8).
    #[derive(Default)]
    pub enum BlendEquation {
        /// Cs·S + Cd·D
        #[default]
        Add,
        /// Cs·S − Cd·D
        Subtract,
        /// Cd·D − Cs·S
        ReverseSubtract,
        /// min(Cs, Cd); factors ignored.
        Min,
        /// max(Cs, Cd); factors ignored.
        Max,
    }
}

impl BlendEquation {
    /// All five equations.
    pub const ALL: [BlendEquation; 5] = [
        BlendEquation::Add,
        BlendEquation::Subtract,
        BlendEquation::ReverseSubtract,
        BlendEquation::Min,
        BlendEquation::Max,
    ];
}

plain_data! {
    /// One half of the blend state: the RGB or the alpha equation with its factors.
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct BlendComponent {
        /// Factor applied to the source (incoming fragment).
        pub src_factor: BlendFactor,
        /// Factor applied to the destination (stored colour).
        pub dst_factor: BlendFactor,
        /// How the two weighted terms combine.
        pub equation: BlendEquation,
    }
}

impl BlendComponent {
    /// `1·src + 0·dst`: blending that changes nothing.
    pub const REPLACE: BlendComponent =
        BlendComponent { src_factor: BlendFactor::One, dst_factor: BlendFactor::Zero, equation: BlendEquation::Add };
    /// `As·src + (1 − As)·dst`.
    pub const OVER: BlendComponent = BlendComponent {
        src_factor: BlendFactor::SrcAlpha,
        dst_factor: BlendFactor::OneMinusSrcAlpha,
        equation: BlendEquation::Add,
    };
    /// `src + dst`: accumulation of passes.
    pub const ADDITIVE: BlendComponent =
        BlendComponent { src_factor: BlendFactor::One, dst_factor: BlendFactor::One, equation: BlendEquation::Add };
}

impl Default for BlendComponent {
    fn default() -> Self {
        BlendComponent::REPLACE
    }
}

plain_data! {
    /// Blending (4.1.8) with separate RGB and alpha (glBlendFuncSeparate, glBlendEquationSeparate).
    #[derive(Default)]
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct BlendState {
        /// GL_BLEND.
        pub enabled: bool,
        /// The RGB equation.
        pub color: BlendComponent,
        /// The alpha equation.
        pub alpha: BlendComponent,
        /// glBlendColor.
        pub constant: [f32; 4],
    }
}

impl BlendState {
    /// Enabled blending with one component for both RGB and alpha.
    pub fn uniform(component: BlendComponent) -> Self {
        BlendState { enabled: true, color: component, alpha: component, constant: [0.0; 4] }
    }
}

plain_data! {
    /// glColorMask: which channels may be written.
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct ColorMask {
        /// Red.
        pub r: bool,
        /// Green.
        pub g: bool,
        /// Blue.
        pub b: bool,
        /// Alpha.
        pub a: bool,
    }
}

impl ColorMask {
    /// Every channel written.
    pub const ALL: ColorMask = ColorMask { r: true, g: true, b: true, a: true };
    /// No channel written (depth/stencil-only passes).
    pub const NONE: ColorMask = ColorMask { r: false, g: false, b: false, a: false };

    /// The mask as four booleans in RGBA order.
    #[must_use]
    pub fn channels(self) -> [bool; 4] {
        [self.r, self.g, self.b, self.a]
    }

    /// True when no channel is written.
    #[must_use]
    pub fn is_none(self) -> bool {
        self == ColorMask::NONE
    }
}

impl Default for ColorMask {
    fn default() -> Self {
        ColorMask::ALL
    }
}

plain_data! {
    /// The alpha test (4.1.4): `alpha compare reference`, reference clamped to [0, 1].
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct AlphaTestState {
        /// GL_ALPHA_TEST.
        pub enabled: bool,
        /// The comparison.
        pub compare: CompareFunction,
        /// The reference value.
        pub reference: f32,
    }
}

impl Default for AlphaTestState {
    fn default() -> Self {
        AlphaTestState { enabled: false, compare: CompareFunction::Always, reference: 0.0 }
    }
}

plain_enum! {
    /// glFrontFace: which winding in window coordinates is front-facing.
    #[derive(Default)]
    pub enum FrontFace {
        /// Counter-clockwise polygons are front-facing (GL's default).
        #[default]
        CounterClockwise,
        /// Clockwise polygons are front-facing.
        Clockwise,
    }
}

plain_enum! {
    /// glCullFace with GL_CULL_FACE.
    #[derive(Default)]
    pub enum CullMode {
        /// No culling.
        #[default]
        None,
        /// Cull front-facing polygons.
        Front,
        /// Cull back-facing polygons.
        Back,
        /// Cull every polygon (points and lines would survive; softgpu draws polygons only).
        FrontAndBack,
    }
}

plain_enum! {
    /// glShadeModel.
    #[derive(Default)]
    pub enum ShadeModel {
        /// Colours interpolated across the primitive.
        #[default]
        Smooth,
        /// Colours of the provoking vertex (the last vertex of each triangle, 2.14.7).
        Flat,
    }
}

plain_data! {
    /// Polygon offset (3.5.5): `o = m·factor + r·units`, limited by `clamp` when it is not 0
    /// (EXT_polygon_offset_clamp).
    #[derive(Default)]
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct PolygonOffsetState {
        /// GL_POLYGON_OFFSET_FILL.
        pub enabled: bool,
        /// Multiplies the maximum depth slope m.
        pub factor: f32,
        /// Multiplies the minimum resolvable depth difference r.
        pub units: f32,
        /// 0 for no clamp; otherwise min(o, clamp) for clamp > 0 and max(o, clamp) for clamp < 0.
        pub clamp: f32,
    }
}

plain_data! {
    /// A rectangle in window pixels, GL convention: (x, y) is the lower-left corner.
    #[derive(Default)]
    pub struct Rect {
        /// Left pixel column.
        pub x: i32,
        /// Bottom pixel row (row 0 is the bottom of the image).
        pub y: i32,
        /// Width in pixels.
        pub width: u32,
        /// Height in pixels.
        pub height: u32,
    }
}

impl Rect {
    /// A rectangle from its lower-left corner and size.
    pub const fn new(x: i32, y: i32, width: u32, height: u32) -> Self {
        Rect { x, y, width, height }
    }
}

plain_data! {
    /// The viewport transform (2.11.1) and depth range.
    pub struct Viewport {
        /// glViewport's x.
        pub x: f32,
        /// glViewport's y.
        pub y: f32,
        /// glViewport's width.
        pub width: f32,
        /// glViewport's height.
        pub height: f32,
        /// glDepthRange near, clamped to [0, 1].
        pub depth_near: f32,
        /// glDepthRange far, clamped to [0, 1].
        pub depth_far: f32,
    }
}

impl Viewport {
    /// A viewport covering `width × height` pixels from the origin, depth range [0, 1].
    pub fn full(width: u32, height: u32) -> Self {
        Viewport { x: 0.0, y: 0.0, width: width as f32, height: height as f32, depth_near: 0.0, depth_far: 1.0 }
    }
}

plain_data! {
    /// Everything the pipeline needs to rasterize and resolve a draw, besides its programs.
    #[cfg_attr(feature = "serde", serde(default))]
    pub struct RenderState {
        /// Viewport and depth range; `None` means the whole target.
        pub viewport: Option<Viewport>,
        /// GL_SCISSOR_TEST with its box; `None` disables the test.
        pub scissor: Option<Rect>,
        /// Winding that is front-facing.
        pub front_face: FrontFace,
        /// Which faces are culled.
        pub cull: CullMode,
        /// Flat or smooth colours.
        pub shade_model: ShadeModel,
        /// Polygon offset for filled polygons.
        pub polygon_offset: PolygonOffsetState,
        /// GL_DEPTH_CLAMP (ARB_depth_clamp): no near/far clipping; window z clamped to the depth range.
        pub depth_clamp: bool,
        /// The alpha test.
        pub alpha_test: AlphaTestState,
        /// The stencil stage.
        pub stencil: StencilState,
        /// The depth test.
        pub depth: DepthState,
        /// Blending.
        pub blend: BlendState,
        /// Channels written.
        pub color_mask: ColorMask,
    }
}

impl Default for RenderState {
    fn default() -> Self {
        RenderState {
            viewport: None,
            scissor: None,
            front_face: FrontFace::CounterClockwise,
            cull: CullMode::None,
            shade_model: ShadeModel::Smooth,
            polygon_offset: PolygonOffsetState::default(),
            depth_clamp: false,
            alpha_test: AlphaTestState::default(),
            stencil: StencilState::default(),
            depth: DepthState::default(),
            blend: BlendState::default(),
            color_mask: ColorMask::ALL,
        }
    }
}
