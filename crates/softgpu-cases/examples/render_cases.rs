//! Renders reference cases through softgpu into PNGs for looking at: `cargo run --release -p
//! softgpu-cases --example render_cases -- OUT_DIR [FILTER]`.

use softgpu::Renderer;
use softgpu_cases::run::rgba8_top_down;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let out = std::path::PathBuf::from(args.first().cloned().unwrap_or_else(|| "target/cases".into()));
    let filter = args.get(1).cloned().unwrap_or_default();
    std::fs::create_dir_all(&out).unwrap();
    let renderer = Renderer::new(0).unwrap();
    let mut cases = softgpu_cases::generate::all_cases();
    cases.extend(softgpu_cases::texture_cases::texture_cases());
    let mut n = 0;
    for case in cases.iter().filter(|c| c.name.contains(&filter)) {
        let output = match softgpu_cases::run_softgpu(case, &renderer) {
            Ok(o) => o,
            Err(e) => {
                eprintln!("error: {e}");
                continue;
            }
        };
        if let Some(rgba) = rgba8_top_down(&output) {
            let path = out.join(format!("{}.png", case.name.replace('/', "__")));
            let file = std::fs::File::create(&path).unwrap();
            let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), output.width, output.height);
            encoder.set_color(png::ColorType::Rgba);
            encoder.set_depth(png::BitDepth::Eight);
            encoder.write_header().unwrap().write_image_data(&rgba).unwrap();
            n += 1;
        }
    }
    println!("{n} cases rendered into {}", out.display());
}
