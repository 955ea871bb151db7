//! [`H5File`]: a file read into memory, queried by path under `catch_unwind`; [`verify`].

use super::*;

/// Run `f` (a call into `hdf5-pure`) so that neither an error nor a panic escapes unnamed.
pub(super) fn guarded<T>(
    shown: &str,
    what: &str,
    f: impl FnOnce() -> Result<T, hdf5_pure::Error>,
) -> Result<T, IoError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(IoError::Damaged {
            path: shown.to_string(),
            detail: format!("{what}: {e}"),
            hint: DEFAULT_HINT.into(),
        }),
        Err(_) => Err(IoError::Damaged {
            path: shown.to_string(),
            detail: format!("{what}: the HDF5 reader failed on inconsistent data"),
            hint: DEFAULT_HINT.into(),
        }),
    }
}

/// An element type a 1-D dataset can hold, for [`H5File::read`].
pub trait Element: Sized {
    /// The type's name in messages ("f64").
    const NAME: &'static str;
    /// The values of a column of this type, or the column back.
    fn take(c: Column) -> Result<Vec<Self>, Column>;
}

macro_rules! element {
    ($t:ty, $variant:ident, $name:literal) => {
        impl Element for $t {
            const NAME: &'static str = $name;
            fn take(c: Column) -> Result<Vec<Self>, Column> {
                match c {
                    Column::$variant(v) => Ok(v),
                    other => Err(other),
                }
            }
        }
    };
}
element!(f64, F64, "f64");
element!(i64, I64, "i64");
element!(u64, U64, "u64");
element!(u32, U32, "u32");
element!(u8, U8, "u8");

/// A file opened for reading (held in memory). Paths as in [`H5Writer`].
pub struct H5File {
    pub(super) path: PathBuf,
    pub(super) shown: String,
    pub(super) size: u64,
    pub(super) file: hdf5_pure::File,
}

impl std::fmt::Debug for H5File {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("H5File").field("path", &self.path).finish()
    }
}

impl H5File {
    /// Open and parse `path`. Empty files, files without the HDF5 signature and files the
    /// parser rejects give [`IoError::Empty`], [`IoError::NotHdf5`], [`IoError::Damaged`].
    pub fn open(path: &Path) -> Result<H5File, IoError> {
        let shown = path.display().to_string();
        let bytes = fs::read(path).map_err(|source| IoError::Os {
            path: shown.clone(),
            action: "read",
            source,
        })?;
        if bytes.is_empty() {
            return Err(IoError::Empty {
                path: shown,
                hint: DEFAULT_HINT.into(),
            });
        }
        let signed = catch_unwind(|| hdf5_pure::is_hdf5_bytes(&bytes)).unwrap_or(false);
        if !signed {
            return Err(IoError::NotHdf5 {
                path: shown,
                hint: DEFAULT_HINT.into(),
            });
        }
        let size = bytes.len() as u64;
        let file = guarded(&shown, "opening", || hdf5_pure::File::from_bytes(bytes))?;
        Ok(H5File {
            path: path.to_path_buf(),
            shown,
            size,
            file,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path as it appears in error messages.
    pub fn shown(&self) -> &str {
        &self.shown
    }

    fn missing(&self, what: String) -> IoError {
        IoError::Missing {
            path: self.shown.clone(),
            what,
            hint: DEFAULT_HINT.into(),
        }
    }

    fn damaged(&self, detail: String) -> IoError {
        IoError::Damaged {
            path: self.shown.clone(),
            detail,
            hint: DEFAULT_HINT.into(),
        }
    }

    /// A rule violation found by a stage reader, as an error naming this file.
    pub fn invalid(&self, detail: impl Into<String>) -> IoError {
        IoError::Invalid {
            path: self.shown.clone(),
            detail: detail.into(),
            hint: DEFAULT_HINT.into(),
        }
    }

    fn group_handle(&self, p: &str) -> Result<hdf5_pure::Group, IoError> {
        if p == "/" {
            return guarded(&self.shown, "root group", || Ok(self.file.root()));
        }
        let parent = parent_of(p);
        let name = &p[p.rfind('/').map_or(0, |i| i + 1)..];
        let siblings = self.child_groups(parent)?;
        if !siblings.iter().any(|s| s == name) {
            return Err(self.missing(format!("group {p}")));
        }
        guarded(&self.shown, &format!("group {p}"), || {
            self.file.group(&p[1..])
        })
    }

    fn child_groups(&self, p: &str) -> Result<Vec<String>, IoError> {
        let g = self.group_handle(p)?;
        let mut v = guarded(&self.shown, &format!("listing group {p}"), || g.groups())?;
        v.sort();
        Ok(v)
    }

    fn child_datasets(&self, p: &str) -> Result<Vec<String>, IoError> {
        let g = self.group_handle(p)?;
        let mut v = guarded(&self.shown, &format!("listing group {p}"), || g.datasets())?;
        v.sort();
        Ok(v)
    }

    /// Whether a group exists at `path`.
    pub fn has_group(&self, path: &str) -> bool {
        normalize(path).is_some_and(|p| self.group_handle(&p).is_ok())
    }

    /// Whether a dataset exists at `path`.
    pub fn has_dataset(&self, path: &str) -> bool {
        normalize(path).is_some_and(|p| {
            let name = &p[p.rfind('/').map_or(0, |i| i + 1)..];
            self.child_datasets(parent_of(&p))
                .is_ok_and(|v| v.iter().any(|s| s == name))
        })
    }

    /// Names of the datasets directly in the group at `path`, sorted.
    pub fn dataset_names(&self, path: &str) -> Result<Vec<String>, IoError> {
        let p = normalize(path).ok_or_else(|| self.missing(format!("group {path}")))?;
        self.child_datasets(&p)
    }

    /// Names of the groups directly in the group at `path`, sorted.
    pub fn group_names(&self, path: &str) -> Result<Vec<String>, IoError> {
        let p = normalize(path).ok_or_else(|| self.missing(format!("group {path}")))?;
        self.child_groups(&p)
    }

    fn dataset_handle(&self, path: &str) -> Result<(String, hdf5_pure::Dataset), IoError> {
        let p = normalize(path).ok_or_else(|| self.missing(format!("dataset {path}")))?;
        let parent = parent_of(&p);
        let name = &p[p.rfind('/').map_or(0, |i| i + 1)..];
        let in_parent = match self.child_datasets(parent) {
            Ok(v) => v,
            Err(IoError::Missing { .. }) => Vec::new(),
            Err(e) => return Err(e),
        };
        if name.is_empty() || !in_parent.iter().any(|s| s == name) {
            return Err(self.missing(format!("dataset {p}")));
        }
        let ds = guarded(&self.shown, &format!("dataset {p}"), || {
            self.file.dataset(&p[1..])
        })?;
        Ok((p, ds))
    }

    /// Attributes of the group or dataset at `object` ("/" for the root). Attributes whose
    /// type has no [`Attr`] counterpart are left out.
    pub fn attrs(&self, object: &str) -> Result<BTreeMap<String, Attr>, IoError> {
        let p = normalize(object).ok_or_else(|| self.missing(format!("object {object}")))?;
        let raw = if p != "/" && self.has_dataset(&p) {
            let (_, ds) = self.dataset_handle(&p)?;
            guarded(&self.shown, &format!("attributes of {p}"), || ds.attrs())?
        } else {
            let g = self.group_handle(&p)?;
            guarded(&self.shown, &format!("attributes of {p}"), || g.attrs())?
        };
        Ok(raw
            .iter()
            .filter_map(|(k, v)| Some((k.clone(), Attr::from_h5(v)?)))
            .collect())
    }

    /// One attribute; missing is an error naming it ("attribute t of /state").
    pub fn attr(&self, object: &str, name: &str) -> Result<Attr, IoError> {
        let mut a = self.attrs(object)?;
        a.remove(name).ok_or_else(|| {
            self.missing(format!(
                "attribute {name} of {}",
                normalize(object).unwrap_or_default()
            ))
        })
    }

    fn wrong_attr(&self, object: &str, name: &str, found: &Attr, expected: &str) -> IoError {
        IoError::WrongType {
            path: self.shown.clone(),
            what: format!(
                "attribute {name} of {}",
                normalize(object).unwrap_or_default()
            ),
            found: found.type_name().into(),
            expected: expected.into(),
            hint: DEFAULT_HINT.into(),
        }
    }

    pub fn attr_str(&self, object: &str, name: &str) -> Result<String, IoError> {
        match self.attr(object, name)? {
            Attr::Str(s) => Ok(s),
            a => Err(self.wrong_attr(object, name, &a, "string")),
        }
    }

    pub fn attr_f64(&self, object: &str, name: &str) -> Result<f64, IoError> {
        match self.attr(object, name)? {
            Attr::F64(v) => Ok(v),
            a => Err(self.wrong_attr(object, name, &a, "f64")),
        }
    }

    /// An unsigned integer attribute (a stored 0/1 `u8` counts).
    pub fn attr_u64(&self, object: &str, name: &str) -> Result<u64, IoError> {
        match self.attr(object, name)? {
            Attr::U64(v) => Ok(v),
            Attr::Bool(b) => Ok(u64::from(b)),
            Attr::I64(v) if v >= 0 => Ok(v as u64),
            a => Err(self.wrong_attr(object, name, &a, "u64")),
        }
    }

    pub fn attr_bool(&self, object: &str, name: &str) -> Result<bool, IoError> {
        match self.attr(object, name)? {
            Attr::Bool(b) => Ok(b),
            a => Err(self.wrong_attr(object, name, &a, "bool")),
        }
    }

    /// An optional attribute: `Ok(None)` when absent, an error when present but unreadable.
    pub fn attr_opt(&self, object: &str, name: &str) -> Result<Option<Attr>, IoError> {
        Ok(self.attrs(object)?.remove(name))
    }

    /// The `units` attribute of the dataset at `path`.
    pub fn units(&self, path: &str) -> Result<String, IoError> {
        self.attr_str(path, "units")
    }

    /// Read the 1-D dataset at `path` in its stored type.
    pub fn dataset(&self, path: &str) -> Result<Column, IoError> {
        let (p, ds) = self.dataset_handle(path)?;
        let what = format!("dataset {p}");
        let shape = guarded(&self.shown, &what, || ds.shape())?;
        if shape.len() != 1 {
            return Err(IoError::WrongType {
                path: self.shown.clone(),
                what,
                found: format!("rank {}", shape.len()),
                expected: "a 1-D array".into(),
                hint: DEFAULT_HINT.into(),
            });
        }
        let dtype = guarded(&self.shown, &what, || ds.dtype())?;
        let elem: u64 = match dtype {
            DType::F64 | DType::I64 | DType::U64 => 8,
            DType::U32 => 4,
            DType::U8 => 1,
            other => {
                return Err(IoError::WrongType {
                    path: self.shown.clone(),
                    what,
                    found: other.to_string(),
                    expected: "f64, i64, u64, u32 or u8".into(),
                    hint: DEFAULT_HINT.into(),
                })
            }
        };
        // Uncompressed data cannot be larger than the file: refuse before allocating.
        if shape[0].saturating_mul(elem) > self.size {
            return Err(self.damaged(format!(
                "{what} claims {} elements, more than the {}-byte file holds",
                shape[0], self.size
            )));
        }
        let col = guarded(&self.shown, &what, || {
            Ok(match dtype {
                DType::F64 => Column::F64(ds.read_f64()?),
                DType::I64 => Column::I64(ds.read_i64()?),
                DType::U64 => Column::U64(ds.read_u64()?),
                DType::U32 => Column::U32(ds.read_u32()?),
                _ => Column::U8(ds.read_u8()?),
            })
        })?;
        if col.len() as u64 != shape[0] {
            return Err(self.damaged(format!(
                "{what} holds {} elements, its shape says {}",
                col.len(),
                shape[0]
            )));
        }
        Ok(col)
    }

    fn wrong_dataset(&self, path: &str, found: &Column, expected: &str) -> IoError {
        IoError::WrongType {
            path: self.shown.clone(),
            what: format!("dataset {}", normalize(path).unwrap_or_default()),
            found: found.dtype_name().into(),
            expected: expected.into(),
            hint: DEFAULT_HINT.into(),
        }
    }

    /// A 1-D dataset of element type `T` (`f64`, `i64`, `u64`, `u32` or `u8`); another type is
    /// [`IoError::WrongType`] naming both.
    pub fn read<T: Element>(&self, path: &str) -> Result<Vec<T>, IoError> {
        T::take(self.dataset(path)?).map_err(|c| self.wrong_dataset(path, &c, T::NAME))
    }

    /// A `u8` dataset of 0/1 as booleans.
    pub fn read_bool(&self, path: &str) -> Result<Vec<bool>, IoError> {
        let v = self.read::<u8>(path)?;
        if let Some(k) = v.iter().position(|&b| b > 1) {
            return Err(self.invalid(format!(
                "dataset {path}[{k}] = {} is not a boolean 0/1",
                v[k]
            )));
        }
        Ok(v.into_iter().map(|b| b == 1).collect())
    }

    /// The standard root attributes.
    pub fn provenance(&self) -> Result<Provenance, IoError> {
        let inputs_text = self.attr_str("/", "inputs")?;
        Ok(Provenance {
            kind: self.attr_str("/", "kind")?,
            format_version: self.attr_u64("/", "format_version")?,
            splash_version: self.attr_str("/", "splash_version")?,
            created: self.attr_str("/", "created")?,
            config: self.attr_str("/", "config")?,
            inputs: parse_inputs(&inputs_text)
                .map_err(|e| self.invalid(format!("root attribute inputs: {e}")))?,
            content_sha256: self.attr_str("/", "content_sha256")?,
        })
    }

    /// Open `path` as a splash file of `kind` and check it: kind, format version and content
    /// hash; returns it with its provenance. `hint` (what to do about it) replaces the default
    /// one in the errors of opening and of the hash check.
    pub fn open_checked(
        path: &Path,
        kind: FileKind,
        format_version: u64,
        hint: Option<&str>,
    ) -> Result<(H5File, Provenance), IoError> {
        let hinted = |e: IoError| match hint {
            Some(h) => e.with_hint(h),
            None => e,
        };
        let f = H5File::open(path).map_err(hinted)?;
        f.expect_kind(kind, format_version)?;
        f.check_content_hash().map_err(hinted)?;
        let prov = f.provenance()?;
        Ok((f, prov))
    }

    /// [`H5File::open_checked`] for a kind read in several format versions, `oldest..=newest`;
    /// returns the file's version too.
    pub fn open_checked_versions(
        path: &Path,
        kind: FileKind,
        oldest: u64,
        newest: u64,
        hint: Option<&str>,
    ) -> Result<(H5File, Provenance, u64), IoError> {
        let hinted = |e: IoError| match hint {
            Some(h) => e.with_hint(h),
            None => e,
        };
        let f = H5File::open(path).map_err(hinted)?;
        let v = f.expect_kind_versions(kind, oldest, newest)?;
        f.check_content_hash().map_err(hinted)?;
        let prov = f.provenance()?;
        Ok((f, prov, v))
    }

    /// Check `kind` and that the format version is in `oldest..=newest`; returns the version.
    pub fn expect_kind_versions(
        &self,
        kind: FileKind,
        oldest: u64,
        newest: u64,
    ) -> Result<u64, IoError> {
        let v = self.attr_u64("/", "format_version")?;
        let wanted = if (oldest..=newest).contains(&v) {
            v
        } else {
            newest
        };
        self.expect_kind(kind, wanted)?;
        Ok(v)
    }

    /// Check `kind` and `format_version`: [`IoError::WrongKind`] for a file of another kind,
    /// [`IoError::FormatVersion`] for another version.
    pub fn expect_kind(&self, kind: FileKind, format_version: u64) -> Result<(), IoError> {
        let found = self.attr_str("/", "kind")?;
        if found != kind.as_str() {
            return Err(IoError::WrongKind {
                path: self.shown.clone(),
                expected: kind.as_str().into(),
                found,
            });
        }
        let v = self.attr_u64("/", "format_version")?;
        if v != format_version {
            return Err(IoError::FormatVersion {
                path: self.shown.clone(),
                found: v,
                expected: format_version,
                splash: env!("CARGO_PKG_VERSION"),
                hint: DEFAULT_HINT.into(),
            });
        }
        Ok(())
    }

    fn load_tree(&self) -> Result<Tree, IoError> {
        let mut tree = Tree {
            root_attrs: self.attrs("/")?,
            ..Tree::default()
        };
        let mut pending = vec!["/".to_string()];
        while let Some(g) = pending.pop() {
            for name in self.child_datasets(&g)? {
                let p = if g == "/" {
                    format!("/{name}")
                } else {
                    format!("{g}/{name}")
                };
                let data = self.dataset(&p)?;
                let attrs = self.attrs(&p)?;
                tree.datasets.insert(p, DatasetEntry { data, attrs });
            }
            for name in self.child_groups(&g)? {
                let p = if g == "/" {
                    format!("/{name}")
                } else {
                    format!("{g}/{name}")
                };
                tree.groups.insert(p.clone(), self.attrs(&p)?);
                pending.push(p);
            }
        }
        Ok(tree)
    }

    /// Recompute the content hash from what the file holds.
    pub fn recompute_content_sha256(&self) -> Result<String, IoError> {
        Ok(self.load_tree()?.content_hash())
    }

    /// Recompute the content hash and compare it with the stored one; a mismatch is
    /// [`IoError::Damaged`]. Returns the hash.
    pub fn check_content_hash(&self) -> Result<String, IoError> {
        let stored = self.attr_str("/", "content_sha256")?;
        let recomputed = self.recompute_content_sha256()?;
        if stored != recomputed {
            return Err(self.damaged(format!(
                "content hash mismatch (stored {stored}, recomputed {recomputed})"
            )));
        }
        Ok(stored)
    }
}

/// Open `path` and return (stored `content_sha256`, recomputed hash); they differ when the
/// data were changed after writing.
pub fn verify(path: &Path) -> Result<(String, String), IoError> {
    let f = H5File::open(path)?;
    let stored = f.attr_str("/", "content_sha256")?;
    Ok((stored, f.recompute_content_sha256()?))
}
