//! The canonical content of a file (sorted paths, attributes, data) and its SHA-256 content hash;
//! path normalisation.

use super::*;

/// One dataset in a [`Tree`]: its data and attributes (`units` among them).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct DatasetEntry {
    pub(super) data: Column,
    pub(super) attrs: BTreeMap<String, Attr>,
}

/// The whole content of a file in canonical form: absolute paths ("/grains/x") in sorted
/// order. The writer builds one; the reader rebuilds one to recompute the hash.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Tree {
    pub(super) root_attrs: BTreeMap<String, Attr>,
    /// Every group except the root, with its attributes.
    pub(super) groups: BTreeMap<String, BTreeMap<String, Attr>>,
    pub(super) datasets: BTreeMap<String, DatasetEntry>,
}

/// Length-prefixed, type-tagged feed into SHA-256, so distinct contents never share a stream.
pub(super) struct Canon(Sha256);

impl Canon {
    pub(super) fn bytes(&mut self, b: &[u8]) {
        self.0.update((b.len() as u64).to_le_bytes());
        self.0.update(b);
    }

    pub(super) fn attrs<'a>(&mut self, attrs: impl Iterator<Item = (&'a String, &'a Attr)>) {
        for (name, a) in attrs {
            self.bytes(b"attr");
            self.bytes(name.as_bytes());
            self.bytes(a.type_name().as_bytes());
            match a {
                Attr::Str(s) => self.bytes(s.as_bytes()),
                Attr::F64(v) => self.bytes(&v.to_le_bytes()),
                Attr::I64(v) => self.bytes(&v.to_le_bytes()),
                Attr::U64(v) => self.bytes(&v.to_le_bytes()),
                Attr::Bool(v) => self.bytes(&[u8::from(*v)]),
            }
        }
    }
}

impl Tree {
    pub(super) fn content_hash(&self) -> String {
        let mut c = Canon(Sha256::new());
        c.bytes(b"splash-h5-content-v1");
        c.bytes(b"root");
        c.attrs(
            self.root_attrs
                .iter()
                .filter(|(k, _)| !UNHASHED_ROOT.contains(&k.as_str())),
        );
        // Groups and datasets interleaved in one sorted path order.
        let mut objects: BTreeMap<&str, Option<&DatasetEntry>> = BTreeMap::new();
        for g in self.groups.keys() {
            objects.insert(g, None);
        }
        for (p, d) in &self.datasets {
            objects.insert(p, Some(d));
        }
        for (path, obj) in objects {
            match obj {
                None => {
                    c.bytes(b"group");
                    c.bytes(path.as_bytes());
                    c.attrs(self.groups[path].iter());
                }
                Some(d) => {
                    c.bytes(b"dataset");
                    c.bytes(path.as_bytes());
                    c.bytes(d.data.dtype_name().as_bytes());
                    c.bytes(&1u64.to_le_bytes()); // rank
                    c.bytes(&(d.data.len() as u64).to_le_bytes());
                    c.bytes(&d.data.le_bytes());
                    c.attrs(d.attrs.iter());
                }
            }
        }
        hex(&c.0.finalize())
    }

    /// Direct children of the group at `prefix` ("/" or "/grains"): (name, full path).
    pub(super) fn child_groups<'a>(
        &'a self,
        prefix: &'a str,
    ) -> impl Iterator<Item = (&'a str, &'a str)> {
        self.groups
            .keys()
            .filter_map(move |p| child_name(prefix, p).map(|n| (n, p.as_str())))
    }

    pub(super) fn child_datasets<'a>(
        &'a self,
        prefix: &'a str,
    ) -> impl Iterator<Item = (&'a str, &'a DatasetEntry)> {
        self.datasets
            .iter()
            .filter_map(move |(p, d)| child_name(prefix, p).map(|n| (n, d)))
    }
}

/// If `path` is a direct child of `prefix`, its last component.
pub(super) fn child_name<'a>(prefix: &str, path: &'a str) -> Option<&'a str> {
    let rest = if prefix == "/" {
        path.strip_prefix('/')?
    } else {
        path.strip_prefix(prefix)?.strip_prefix('/')?
    };
    (!rest.is_empty() && !rest.contains('/')).then_some(rest)
}

pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of a byte string, as hex (e.g. for an input's config section).
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// "/a/b" from "a/b", "/a/b/" or "/a//b"; `None` for names HDF5 cannot hold.
pub(super) fn normalize(path: &str) -> Option<String> {
    let parts: Vec<&str> = path.split('/').filter(|s| !s.is_empty()).collect();
    if parts.iter().any(|p| *p == "." || *p == "..") {
        return None;
    }
    Some(format!("/{}", parts.join("/")))
}

pub(super) fn parent_of(path: &str) -> &str {
    match path.rfind('/') {
        Some(0) | None => "/",
        Some(i) => &path[..i],
    }
}
