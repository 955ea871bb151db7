//! Tables: a group of equal-length 1-D columns, each with units, plus a `rows` group
//! attribute. Stage files with one row per item (`/injections/*`, `/ejecta/*`) are tables.

use super::h5::{Column, H5File, H5Writer};
use super::IoError;

/// One named column of a [`Table`].
#[derive(Clone, Debug, PartialEq)]
pub struct TableColumn {
    pub name: String,
    /// "m", "m/s", "kg", "1" for dimensionless, ...
    pub units: String,
    pub data: Column,
}

/// Equal-length columns, in insertion order when built, in name order when read back.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    pub columns: Vec<TableColumn>,
}

impl Table {
    pub fn new() -> Table {
        Table::default()
    }

    /// Add a column (equal lengths are checked when the table is written).
    pub fn push(&mut self, name: &str, units: &str, data: impl Into<Column>) -> &mut Self {
        self.columns.push(TableColumn {
            name: name.into(),
            units: units.into(),
            data: data.into(),
        });
        self
    }

    /// Number of rows (that of the first column; 0 for a table without columns).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.data.len())
    }

    pub fn column(&self, name: &str) -> Option<&TableColumn> {
        self.columns.iter().find(|c| c.name == name)
    }

    pub fn f64(&self, name: &str) -> Option<&[f64]> {
        match &self.column(name)?.data {
            Column::F64(v) => Some(v),
            _ => None,
        }
    }

    pub fn u64(&self, name: &str) -> Option<&[u64]> {
        match &self.column(name)?.data {
            Column::U64(v) => Some(v),
            _ => None,
        }
    }

    pub fn u32(&self, name: &str) -> Option<&[u32]> {
        match &self.column(name)?.data {
            Column::U32(v) => Some(v),
            _ => None,
        }
    }

    pub fn i64(&self, name: &str) -> Option<&[i64]> {
        match &self.column(name)?.data {
            Column::I64(v) => Some(v),
            _ => None,
        }
    }

    pub fn u8(&self, name: &str) -> Option<&[u8]> {
        match &self.column(name)?.data {
            Column::U8(v) => Some(v),
            _ => None,
        }
    }

    /// A boolean column (stored as u8 0/1).
    pub fn bools(&self, name: &str) -> Option<Vec<bool>> {
        let v = self.u8(name)?;
        v.iter()
            .all(|&b| b <= 1)
            .then(|| v.iter().map(|&b| b == 1).collect())
    }
}

impl H5Writer {
    /// Write `table` as the group `group`: one dataset per column and the attribute `rows`.
    /// Columns of unequal length make [`H5Writer::write`] refuse.
    pub fn table(&mut self, group: &str, table: &Table) -> &mut Self {
        let rows = table.rows();
        for c in &table.columns {
            if c.data.len() != rows {
                self.refuse(format!(
                    "table {group}: column {} has {} rows, column {} has {rows}",
                    c.name,
                    c.data.len(),
                    table.columns[0].name
                ));
            }
            self.dataset(&format!("{group}/{}", c.name), &c.units, c.data.clone());
        }
        self.group_attr(group, "rows", rows as u64)
    }
}

impl H5File {
    /// Read the table in `group`: every dataset in it, checked for equal length and against the
    /// `rows` attribute.
    pub fn read_table(&self, group: &str) -> Result<Table, IoError> {
        let rows = self.attr_u64(group, "rows")?;
        let mut t = Table::new();
        for name in self.dataset_names(group)? {
            let p = format!("{}/{name}", group.trim_end_matches('/'));
            let data = self.dataset(&p)?;
            if data.len() as u64 != rows {
                return Err(self.invalid(format!(
                    "table {group}: column {name} has {} rows, the table {rows}",
                    data.len()
                )));
            }
            t.columns.push(TableColumn {
                name,
                units: self.units(&p)?,
                data,
            });
        }
        Ok(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::FileKind;

    #[test]
    fn table_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("e.h5");
        let mut t = Table::new();
        t.push("speed", "m/s", vec![1.0, 2.0])
            .push("seed", "1", vec![5u64, 6])
            .push("rebound", "1", &[true, false][..]);
        let mut w = H5Writer::new(FileKind::Ejecta, 1, "", &[]);
        w.table("/injections", &t);
        w.write(&p).unwrap();
        let f = H5File::open(&p).unwrap();
        let r = f.read_table("/injections").unwrap();
        assert_eq!(r.rows(), 2);
        assert_eq!(r.f64("speed").unwrap(), &[1.0, 2.0]);
        assert_eq!(r.u64("seed").unwrap(), &[5, 6]);
        assert_eq!(r.bools("rebound").unwrap(), vec![true, false]);
        assert_eq!(r.column("speed").unwrap().units, "m/s");
    }

    #[test]
    fn unequal_columns_refused() {
        let dir = tempfile::tempdir().unwrap();
        let mut t = Table::new();
        t.push("a", "m", vec![1.0, 2.0]).push("b", "m", vec![1.0]);
        let mut w = H5Writer::new(FileKind::Ejecta, 1, "", &[]);
        w.table("ejecta", &t);
        let e = w.write(&dir.path().join("e.h5")).unwrap_err().to_string();
        assert!(e.contains("column b has 1 rows"), "{e}");
    }
}
