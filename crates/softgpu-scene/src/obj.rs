//! Wavefront OBJ import: positions, texture coordinates and normals of `v`/`vt`/`vn`, polygons of
//! `f` (triangulated as fans, negative indices relative to the end), errors with file and line.

use std::path::Path;

use thiserror::Error;

/// An OBJ file's triangles, de-indexed per corner and re-indexed by distinct corner tuples.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjMesh {
    /// Corner positions.
    pub positions: Vec<[f32; 3]>,
    /// Corner normals (as given; `None` when the file has none for some corner).
    pub normals: Option<Vec<[f32; 3]>>,
    /// Corner texture coordinates (`vt` u, v).
    pub texcoords: Option<Vec<[f32; 2]>>,
    /// Triangles, counter-clockwise as written.
    pub indices: Vec<u32>,
}

/// Errors reading an OBJ file; each names the file and, where there is one, the line.
#[derive(Debug, Error)]
pub enum ObjError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The path tried.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A line could not be understood.
    #[error("{path}:{line}: {message}")]
    Syntax {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong, with the value.
        message: String,
    },
}

/// Reads an OBJ file.
pub fn load(path: &Path) -> Result<ObjMesh, ObjError> {
    let text =
        std::fs::read_to_string(path).map_err(|source| ObjError::Io { path: path.display().to_string(), source })?;
    parse(&text, &path.display().to_string())
}

/// Parses OBJ text; `name` is used in errors.
pub fn parse(text: &str, name: &str) -> Result<ObjMesh, ObjError> {
    let mut v: Vec<[f32; 3]> = Vec::new();
    let mut vt: Vec<[f32; 2]> = Vec::new();
    let mut vn: Vec<[f32; 3]> = Vec::new();
    let mut corners: Vec<(usize, Option<usize>, Option<usize>)> = Vec::new();
    let mut lookup = std::collections::HashMap::new();
    let mut indices = Vec::new();
    for (n, raw) in text.lines().enumerate() {
        let line = n + 1;
        let err = |message: String| ObjError::Syntax { path: name.to_string(), line, message };
        let content = raw.split('#').next().unwrap_or("").trim();
        let mut words = content.split_whitespace();
        let Some(keyword) = words.next() else { continue };
        let numbers = |words: std::str::SplitWhitespace<'_>, count: usize| -> Result<Vec<f32>, ObjError> {
            let values: Vec<&str> = words.collect();
            if values.len() < count {
                return Err(err(format!("'{keyword}' needs {count} numbers, found {}", values.len())));
            }
            values
                .iter()
                .take(count)
                .map(|w| match w.parse::<f32>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(err(format!("'{w}' is not a finite number"))),
                })
                .collect()
        };
        match keyword {
            "v" => {
                let p = numbers(words, 3)?;
                v.push([p[0], p[1], p[2]]);
            }
            "vt" => {
                let t = numbers(words, 2)?;
                vt.push([t[0], t[1]]);
            }
            "vn" => {
                let p = numbers(words, 3)?;
                vn.push([p[0], p[1], p[2]]);
            }
            "f" => {
                let mut face = Vec::new();
                for word in words {
                    let mut parts = word.split('/');
                    let resolve = |part: Option<&str>, len: usize, what: &str| -> Result<Option<usize>, ObjError> {
                        match part {
                            None | Some("") => Ok(None),
                            Some(s) => {
                                let i: i64 = s.parse().map_err(|_| err(format!("'{s}' is not a {what} index")))?;
                                let resolved = if i > 0 { i - 1 } else { len as i64 + i };
                                if i == 0 || resolved < 0 || resolved >= len as i64 {
                                    return Err(err(format!("{what} index {i} is out of range (there are {len})")));
                                }
                                Ok(Some(resolved as usize))
                            }
                        }
                    };
                    let p = resolve(parts.next(), v.len(), "vertex")?
                        .ok_or_else(|| err(format!("'{word}' has no vertex index")))?;
                    let t = resolve(parts.next(), vt.len(), "texture coordinate")?;
                    let nrm = resolve(parts.next(), vn.len(), "normal")?;
                    let key = (p, t, nrm);
                    let index = *lookup.entry(key).or_insert_with(|| {
                        corners.push(key);
                        corners.len() - 1
                    });
                    face.push(index as u32);
                }
                if face.len() < 3 {
                    return Err(err(format!("a face needs at least 3 corners, found {}", face.len())));
                }
                for k in 1..face.len() - 1 {
                    indices.extend_from_slice(&[face[0], face[k], face[k + 1]]);
                }
            }
            // Grouping, materials and smoothing do not change the geometry.
            "o" | "g" | "s" | "usemtl" | "mtllib" | "l" | "p" => {}
            other => return Err(err(format!("unknown statement '{other}'"))),
        }
    }
    if indices.is_empty() {
        return Err(ObjError::Syntax { path: name.to_string(), line: 0, message: "no faces".into() });
    }
    let all_normals = corners.iter().all(|c| c.2.is_some());
    let all_texcoords = corners.iter().all(|c| c.1.is_some());
    Ok(ObjMesh {
        positions: corners.iter().map(|c| v[c.0]).collect(),
        normals: all_normals.then(|| corners.iter().map(|c| vn[c.2.unwrap_or(0)]).collect()),
        texcoords: all_texcoords.then(|| corners.iter().map(|c| vt[c.1.unwrap_or(0)]).collect()),
        indices,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_become_fans_and_corners_are_shared() {
        let obj = "# a unit square\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1 4/4/1\n";
        let mesh = parse(obj, "square.obj").unwrap();
        assert_eq!(mesh.indices, vec![0, 1, 2, 0, 2, 3]);
        assert_eq!(mesh.positions.len(), 4);
        assert_eq!(mesh.texcoords.as_ref().unwrap()[2], [1.0, 1.0]);
        assert_eq!(mesh.normals.as_ref().unwrap()[0], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn negative_indices_count_from_the_end() {
        let mesh = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n", "t.obj").unwrap();
        assert_eq!(mesh.indices, vec![0, 1, 2]);
        assert!(mesh.normals.is_none() && mesh.texcoords.is_none());
    }

    #[test]
    fn errors_name_the_file_line_and_value() {
        let cases = [
            ("v 0 0\n", "t.obj:1: 'v' needs 3 numbers, found 2"),
            ("v 0 0 nan\n", "t.obj:1: 'nan' is not a finite number"),
            ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", "t.obj:4: vertex index 7 is out of range (there are 3)"),
            ("v 0 0 0\nf 1 1\n", "t.obj:2: a face needs at least 3 corners, found 2"),
            ("bogus 1 2\n", "t.obj:1: unknown statement 'bogus'"),
            ("v 0 0 0\n", "t.obj:0: no faces"),
        ];
        for (text, message) in cases {
            assert_eq!(parse(text, "t.obj").unwrap_err().to_string(), message);
        }
        let missing = load(Path::new("/no/such/model.obj")).unwrap_err().to_string();
        assert!(missing.starts_with("/no/such/model.obj: cannot read"), "{missing}");
    }
}
