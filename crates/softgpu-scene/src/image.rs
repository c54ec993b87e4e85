//! Image output: PNG files written whole or not at all.

use std::io::Write;
use std::path::Path;

/// Writes 8-bit RGBA pixels (rows top-down) as a PNG with no time-dependent metadata. The file is
/// written to a temporary name beside the target and renamed, so a failed write never leaves a
/// partial file under the requested name.
pub fn write_png_rgba8(path: &Path, width: u32, height: u32, rgba: &[u8]) -> std::io::Result<()> {
    let mut bytes = Vec::new();
    {
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        writer.write_image_data(rgba).map_err(std::io::Error::other)?;
    }
    write_atomically(path, &bytes)
}

/// Writes `bytes` to a temporary name beside `path` and renames it into place, so a failed write
/// never leaves a partial file under the requested name. The temporary name is unique per process
/// and call, so concurrent writers of the same path (threads or processes) never share it: the
/// last rename wins with a whole file.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    static WRITES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = WRITES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let file_name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{file_name}.{}-{n}.partial", std::process::id()));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Reads an 8-bit RGBA (or RGB) PNG into (width, height, RGBA rows top-down).
pub fn read_png_rgba8(path: &Path) -> std::io::Result<(u32, u32, Vec<u8>)> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path)?));
    let mut reader = decoder.read_info().map_err(std::io::Error::other)?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).map_err(std::io::Error::other)?;
    buf.truncate(info.buffer_size());
    let rgba = match (info.color_type, info.bit_depth) {
        (png::ColorType::Rgba, png::BitDepth::Eight) => buf,
        (png::ColorType::Rgb, png::BitDepth::Eight) => buf.chunks(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect(),
        other => return Err(std::io::Error::other(format!("{}: unsupported PNG layout {other:?}", path.display()))),
    };
    Ok((info.width, info.height, rgba))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concurrent_writers_of_one_path_all_succeed_with_a_whole_file() {
        let dir = std::env::temp_dir().join(format!("softgpu-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("same.bin");
        let contents: Vec<Vec<u8>> = (0..8u8).map(|k| vec![k; 64 * 1024]).collect();
        std::thread::scope(|scope| {
            let handles: Vec<_> = contents.iter().map(|c| scope.spawn(|| write_atomically(&path, c))).collect();
            for h in handles {
                h.join().unwrap().expect("every concurrent write succeeds");
            }
        });
        let written = std::fs::read(&path).unwrap();
        assert!(contents.contains(&written), "the file is one writer's bytes, whole");
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(left, vec![std::ffi::OsString::from("same.bin")], "no temporary files left");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
