//! Resolving mesh file names of a URDF (`package://NAME/...`, `file://...`, relative or absolute
//! paths) through a map from package names to folders, without ROS.

use std::collections::BTreeMap;
use std::path::{Component, Path, PathBuf};

use crate::{Error, Result};

/// Where each ROS package of a robot description lives on disk.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct PackageMap {
    roots: BTreeMap<String, PathBuf>,
}

impl PackageMap {
    /// An empty map: only relative and absolute paths resolve.
    pub fn new() -> Self {
        Self::default()
    }

    /// Maps package `name` to the folder `root`.
    pub fn insert(&mut self, name: impl Into<String>, root: impl Into<PathBuf>) {
        self.roots.insert(name.into(), root.into());
    }

    /// Resolves `filename` as written in a URDF. Relative paths are taken from `base_dir` (the
    /// URDF's folder). A `package://` path must name a mapped package and stay inside its folder.
    pub fn resolve(&self, filename: &str, base_dir: &Path) -> Result<PathBuf> {
        let err = |message: String| Error::Mesh { path: filename.to_owned(), message };
        if let Some(rest) = filename.strip_prefix("package://") {
            let (package, inner) = rest.split_once('/').ok_or_else(|| err("expected package://NAME/PATH".into()))?;
            let root = self.roots.get(package).ok_or_else(|| {
                let known: Vec<_> = self.roots.keys().map(String::as_str).collect();
                err(format!("package '{package}' is not in the package map (known: {})", if known.is_empty() { "none".to_owned() } else { known.join(", ") }))
            })?;
            let root = normalize(root);
            let path = normalize(&root.join(inner));
            if !path.starts_with(&root) || Path::new(inner).is_absolute() {
                return Err(err(format!("path escapes the root of package '{package}'")));
            }
            return Ok(path);
        }
        let path = filename.strip_prefix("file://").unwrap_or(filename);
        Ok(normalize(&base_dir.join(path)))
    }
}

/// Removes `.` and resolves `..` lexically (symbolic links are not followed).
fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for component in path.components() {
        match component {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> PackageMap {
        let mut map = PackageMap::new();
        map.insert("arm", "/data/arm_description");
        map
    }

    #[test]
    fn package_path_resolves_inside_its_root() {
        let p = map().resolve("package://arm/meshes/./link.stl", Path::new("/x")).unwrap();
        assert_eq!(p, PathBuf::from("/data/arm_description/meshes/link.stl"));
        let p = map().resolve("package://arm/meshes/../urdf/l.stl", Path::new("/x")).unwrap();
        assert_eq!(p, PathBuf::from("/data/arm_description/urdf/l.stl"));
    }

    #[test]
    fn escaping_package_path_is_refused() {
        for name in ["package://arm/../secret.stl", "package://arm/meshes/../../../etc/passwd", "package://arm//etc/passwd"] {
            let e = map().resolve(name, Path::new("/x")).unwrap_err();
            assert!(e.to_string().contains("escapes"), "{name}: {e}");
        }
    }

    #[test]
    fn unknown_package_names_the_known_ones() {
        let e = map().resolve("package://other/m.stl", Path::new("/x")).unwrap_err();
        assert!(e.to_string().contains("'other'") && e.to_string().contains("arm"), "{e}");
    }

    #[test]
    fn relative_and_file_paths() {
        assert_eq!(map().resolve("../meshes/a.stl", Path::new("/r/urdf")).unwrap(), PathBuf::from("/r/meshes/a.stl"));
        assert_eq!(map().resolve("file:///abs/a.stl", Path::new("/r")).unwrap(), PathBuf::from("/abs/a.stl"));
    }
}
