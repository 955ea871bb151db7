//! [`H5Writer`]: builds a file in memory and writes it atomically; [`write_atomic`].

use super::*;

static TMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Builds a file in memory, then writes it atomically with [`H5Writer::write`].
///
/// Paths are absolute or relative to the root ("grains/x" = "/grains/x"); parent groups are
/// created as needed. Mistakes (a dataset without units, a path used twice, a reserved root
/// attribute) are collected and reported by `write`, before anything touches the disk.
#[derive(Clone, Debug)]
pub struct H5Writer {
    pub(super) tree: Tree,
    pub(super) problems: Vec<String>,
}

impl H5Writer {
    /// A file of `kind` with the standard root attributes (`created` and `content_sha256` are
    /// filled in by [`write`](Self::write)). `inputs` are (name, content hash) pairs.
    pub fn new(
        kind: FileKind,
        format_version: u64,
        config_toml: &str,
        inputs: &[(String, String)],
    ) -> H5Writer {
        let mut w = H5Writer {
            tree: Tree::default(),
            problems: Vec::new(),
        };
        for (name, hash) in inputs {
            if name.is_empty() || name.contains(['=', '\n', '\r']) || hash.contains(['\n', '\r']) {
                w.problems.push(format!(
                    "input name {name:?} / hash {hash:?}: names must be non-empty and contain \
                     no '=' or line break"
                ));
            }
        }
        let a = &mut w.tree.root_attrs;
        a.insert("kind".into(), Attr::from(kind.as_str()));
        a.insert("format_version".into(), Attr::U64(format_version));
        a.insert(
            "splash_version".into(),
            Attr::from(env!("CARGO_PKG_VERSION")),
        );
        a.insert("config".into(), Attr::from(config_toml));
        a.insert("inputs".into(), Attr::Str(format_inputs(inputs)));
        w
    }

    /// Set a root attribute (not one of the standard ones).
    pub fn root_attr(&mut self, name: &str, value: impl Into<Attr>) -> &mut Self {
        if RESERVED_ROOT.contains(&name) {
            self.problems.push(format!(
                "root attribute `{name}` is set by the writer itself"
            ));
        } else if name.is_empty() {
            self.problems.push("empty root attribute name".into());
        } else {
            self.tree.root_attrs.insert(name.into(), value.into());
        }
        self
    }

    /// Create the group at `path` and its parents (idempotent).
    pub fn group(&mut self, path: &str) -> &mut Self {
        let Some(p) = normalize(path) else {
            self.problems.push(format!("invalid group path {path:?}"));
            return self;
        };
        let mut cur = String::new();
        for part in p.split('/').filter(|s| !s.is_empty()) {
            cur.push('/');
            cur.push_str(part);
            if self.tree.datasets.contains_key(&cur) {
                self.problems
                    .push(format!("{cur} is a dataset and cannot also be a group"));
                return self;
            }
            self.tree.groups.entry(cur.clone()).or_default();
        }
        self
    }

    /// Set an attribute on the group at `path` (created if needed).
    pub fn group_attr(&mut self, path: &str, name: &str, value: impl Into<Attr>) -> &mut Self {
        let Some(p) = normalize(path) else {
            self.problems.push(format!("invalid group path {path:?}"));
            return self;
        };
        if p == "/" {
            return self.root_attr(name, value);
        }
        self.group(&p);
        if let Some(g) = self.tree.groups.get_mut(&p) {
            g.insert(name.into(), value.into());
        }
        self
    }

    /// Add the 1-D dataset `path` with its `units` ("m", "m/s", "kg", "1" for dimensionless;
    /// empty is refused).
    pub fn dataset(&mut self, path: &str, units: &str, data: impl Into<Column>) -> &mut Self {
        let p = match normalize(path) {
            Some(p) if p != "/" => p,
            _ => {
                self.problems.push(format!("invalid dataset path {path:?}"));
                return self;
            }
        };
        if units.trim().is_empty() {
            self.problems.push(format!(
                "dataset {p} has no units (use \"1\" for a dimensionless quantity)"
            ));
        }
        if self.tree.datasets.contains_key(&p) || self.tree.groups.contains_key(&p) {
            self.problems.push(format!("{p} written twice"));
            return self;
        }
        let parent = parent_of(&p).to_string();
        if parent != "/" {
            self.group(&parent);
        }
        let mut attrs = BTreeMap::new();
        attrs.insert("units".to_string(), Attr::from(units));
        self.tree.datasets.insert(
            p,
            DatasetEntry {
                data: data.into(),
                attrs,
            },
        );
        self
    }

    /// Set an extra attribute on an already added dataset.
    pub fn dataset_attr(&mut self, path: &str, name: &str, value: impl Into<Attr>) -> &mut Self {
        let p = normalize(path).unwrap_or_default();
        match self.tree.datasets.get_mut(&p) {
            Some(d) if name != "units" => {
                d.attrs.insert(name.into(), value.into());
            }
            Some(_) => self
                .problems
                .push(format!("{p}: set units with `dataset`, not `dataset_attr`")),
            None => self
                .problems
                .push(format!("attribute `{name}` on missing dataset {path}")),
        }
        self
    }

    /// Record a problem found by a higher layer; `write` will refuse with it.
    pub fn refuse(&mut self, problem: impl Into<String>) -> &mut Self {
        self.problems.push(problem.into());
        self
    }

    /// The content hash the file will carry (independent of the time of writing).
    pub fn content_sha256(&self) -> String {
        self.tree.content_hash()
    }

    /// Serialise to HDF5 bytes with the given `created` stamp. Returns (bytes, content hash).
    pub(super) fn to_bytes(&self, created: &str) -> Result<(Vec<u8>, String), String> {
        if let Some(p) = self.problems.first() {
            return Err(if self.problems.len() > 1 {
                format!("{p} (and {} more problems)", self.problems.len() - 1)
            } else {
                p.clone()
            });
        }
        let hash = self.tree.content_hash();
        let mut root_attrs = self.tree.root_attrs.clone();
        root_attrs.insert("created".into(), Attr::from(created));
        root_attrs.insert("content_sha256".into(), Attr::Str(hash.clone()));

        let mut fb = FileBuilder::new();
        for (k, v) in &root_attrs {
            fb.set_attr(k, v.to_h5());
        }
        fill(&mut fb, &self.tree, "/");
        let bytes = catch_unwind(AssertUnwindSafe(|| fb.finish()))
            .map_err(|_| "the HDF5 encoder panicked".to_string())?
            .map_err(|e| format!("HDF5 encoder: {e}"))?;
        Ok((bytes, hash))
    }

    /// Write the file atomically to `path`; returns its content hash.
    ///
    /// The bytes go to `.<name>.tmp-<pid>-<n>` in the same folder, are fsynced, and the
    /// temporary file is renamed over `path`. On any failure the temporary file is removed and
    /// an existing `path` is left as it was.
    pub fn write(&self, path: &Path) -> Result<String, IoError> {
        let shown = path.display().to_string();
        let (bytes, hash) = self
            .to_bytes(&utc_now_iso8601())
            .map_err(|detail| IoError::Write {
                path: shown.clone(),
                detail,
            })?;
        write_atomic(path, &bytes)?;
        Ok(hash)
    }
}

/// Write `bytes` to `path` through a temporary file in the same folder, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let shown = path.display().to_string();
    let name = path
        .file_name()
        .ok_or_else(|| IoError::Write {
            path: shown.clone(),
            detail: "the path has no file name".into(),
        })?
        .to_string_lossy()
        .into_owned();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let n = TMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{name}.tmp-{}-{n}", std::process::id()));
    let os = |action: &'static str| {
        let p = shown.clone();
        move |source| IoError::Os {
            path: p,
            action,
            source,
        }
    };
    let result = (|| {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(os("create a temporary file next to it"))?;
        f.write_all(bytes).map_err(os("write"))?;
        f.sync_all().map_err(os("fsync"))?;
        drop(f);
        fs::rename(&tmp, path).map_err(os("rename the temporary file over it"))
    })();
    match result {
        Ok(()) => {
            // Make the rename itself durable; not every platform can open a folder.
            if let Ok(d) = fs::File::open(&dir) {
                let _ = d.sync_all();
            }
            Ok(())
        }
        Err(e) => {
            let _ = fs::remove_file(&tmp);
            Err(e)
        }
    }
}

/// The builder operations `FileBuilder` (root) and `GroupBuilder` share.
pub(super) trait Node {
    fn dataset(&mut self, name: &str) -> &mut DatasetBuilder;
    fn subgroup(&mut self, name: &str) -> GroupBuilder;
    fn add(&mut self, g: FinishedGroup);
}

/// The two builders of the HDF5 crate have the same methods but no common trait.
macro_rules! impl_node {
    ($($builder:ty),*) => {$(
        impl Node for $builder {
            fn dataset(&mut self, name: &str) -> &mut DatasetBuilder {
                self.create_dataset(name)
            }
            fn subgroup(&mut self, name: &str) -> GroupBuilder {
                self.create_group(name)
            }
            fn add(&mut self, g: FinishedGroup) {
                self.add_group(g)
            }
        }
    )*};
}
impl_node!(FileBuilder, GroupBuilder);

pub(super) fn fill<N: Node>(node: &mut N, tree: &Tree, prefix: &str) {
    for (name, d) in tree.child_datasets(prefix) {
        let b = node.dataset(name);
        d.data.to_builder(b);
        for (k, v) in &d.attrs {
            b.set_attr(k, v.to_h5());
        }
    }
    for (name, full) in tree.child_groups(prefix) {
        let mut g = node.subgroup(name);
        for (k, v) in &tree.groups[full] {
            g.set_attr(k, v.to_h5());
        }
        fill(&mut g, tree, full);
        node.add(g.finish());
    }
}
