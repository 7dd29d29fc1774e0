//! Columnar tables to Apache Parquet, through the `parquet` crate's column writers (its Arrow
//! layer left out: Arrow would add about 40 crates to a 2-core build for the handful of column
//! kinds a dataset needs).
//!
//! Columns are nullable (OPTIONAL) and lists use the standard three-level LIST layout
//! (`optional group name (LIST) { repeated group list { optional T element; } }`), which is
//! what pyarrow writes by default, so a reader sees the same schema as for a pyarrow-written
//! file: `int64`, `float`, `double`, `bool`, `string`, `list<element: T>`. Snappy-compressed,
//! as pandas and pyarrow write by default.

use std::io::Write;
use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, FloatType, Int64Type};
use parquet::errors::ParquetError;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::{SerializedColumnWriter, SerializedFileWriter};
use parquet::schema::types::{Type, TypePtr};

/// One column's values, a row each.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// `int64`.
    I64(Vec<i64>),
    /// `float` (32-bit).
    F32(Vec<f32>),
    /// `double`.
    F64(Vec<f64>),
    /// `bool`.
    Bool(Vec<bool>),
    /// `string` (UTF-8).
    Str(Vec<String>),
    /// `list<float>`: every row the same `width` values, concatenated.
    F32Rows {
        /// Values per row.
        width: usize,
        /// `rows × width` values, row by row.
        values: Vec<f32>,
    },
    /// `list<double>`, rows of any length.
    F64Lists(Vec<Vec<f64>>),
    /// `list<int64>`, rows of any length.
    I64Lists(Vec<Vec<i64>>),
    /// `list<string>`, rows of any length.
    StrLists(Vec<Vec<String>>),
}

impl Column {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        match self {
            Self::I64(v) => v.len(),
            Self::F32(v) => v.len(),
            Self::F64(v) => v.len(),
            Self::Bool(v) => v.len(),
            Self::Str(v) => v.len(),
            Self::F32Rows { width, values } => values.len() / (*width).max(1),
            Self::F64Lists(v) => v.len(),
            Self::I64Lists(v) => v.len(),
            Self::StrLists(v) => v.len(),
        }
    }

    fn physical(&self) -> PhysicalType {
        match self {
            Self::I64(_) | Self::I64Lists(_) => PhysicalType::INT64,
            Self::F32(_) | Self::F32Rows { .. } => PhysicalType::FLOAT,
            Self::F64(_) | Self::F64Lists(_) => PhysicalType::DOUBLE,
            Self::Bool(_) => PhysicalType::BOOLEAN,
            Self::Str(_) | Self::StrLists(_) => PhysicalType::BYTE_ARRAY,
        }
    }

    fn is_list(&self) -> bool {
        matches!(
            self,
            Self::F32Rows { .. } | Self::F64Lists(_) | Self::I64Lists(_) | Self::StrLists(_)
        )
    }

    fn is_string(&self) -> bool {
        matches!(self, Self::Str(_) | Self::StrLists(_))
    }
}

/// A table: named columns of equal length, and key-value metadata for the file footer.
#[derive(Clone, Debug, Default)]
pub struct Table {
    columns: Vec<(String, Column)>,
    metadata: Vec<(String, String)>,
}

impl Table {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a column (in order).
    pub fn column(mut self, name: &str, column: Column) -> Self {
        self.columns.push((name.to_string(), column));
        self
    }

    /// Adds a footer metadata entry (e.g. `pandas`, for pandas' index).
    pub fn metadata(mut self, key: &str, value: String) -> Self {
        self.metadata.push((key.to_string(), value));
        self
    }

    /// Number of rows (of the first column).
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |(_, c)| c.rows())
    }

    /// Writes the table as one Parquet file (one row group). A column of another length than
    /// the first, or a row of another width, is an error.
    pub fn write<W: Write + Send>(&self, out: W) -> Result<(), ParquetError> {
        let rows = self.rows();
        for (name, c) in &self.columns {
            if c.rows() != rows {
                return Err(ParquetError::General(format!(
                    "column {name} has {} rows, the table {rows}",
                    c.rows()
                )));
            }
            if let Column::F32Rows { width, values } = c
                && (*width == 0 || values.len() % width != 0)
            {
                return Err(ParquetError::General(format!(
                    "column {name}: {} values are not rows of {width}",
                    values.len()
                )));
            }
        }
        let metadata = (!self.metadata.is_empty()).then(|| {
            self.metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.clone(), v.clone()))
                .collect()
        });
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata(metadata)
            .set_created_by(format!("glovetwin {}", env!("CARGO_PKG_VERSION")))
            .build();
        let mut writer = SerializedFileWriter::new(out, self.schema()?, Arc::new(props))?;
        let mut group = writer.next_row_group()?;
        for (_, column) in &self.columns {
            let Some(mut w) = group.next_column()? else {
                return Err(ParquetError::General(
                    "fewer columns than the schema".into(),
                ));
            };
            write_column(&mut w, column)?;
            w.close()?;
        }
        group.close()?;
        writer.close()?;
        Ok(())
    }

    fn schema(&self) -> Result<TypePtr, ParquetError> {
        let fields = self
            .columns
            .iter()
            .map(|(name, c)| field(name, c).map(Arc::new))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Arc::new(
            Type::group_type_builder("schema")
                .with_fields(fields)
                .build()?,
        ))
    }
}

/// The schema node of one column.
fn field(name: &str, c: &Column) -> Result<Type, ParquetError> {
    let leaf = |leaf_name: &str| {
        Type::primitive_type_builder(leaf_name, c.physical())
            .with_repetition(Repetition::OPTIONAL)
            .with_logical_type(c.is_string().then_some(LogicalType::String))
            .build()
    };
    if !c.is_list() {
        return leaf(name);
    }
    let list = Type::group_type_builder("list")
        .with_repetition(Repetition::REPEATED)
        .with_fields(vec![Arc::new(leaf("element")?)])
        .build()?;
    Type::group_type_builder(name)
        .with_repetition(Repetition::OPTIONAL)
        .with_logical_type(Some(LogicalType::List))
        .with_fields(vec![Arc::new(list)])
        .build()
}

/// Definition and repetition levels of list rows of these lengths (all present, elements
/// non-null): a value is at level 3 and starts its row at repetition 0; an empty row is one
/// entry at definition level 1 (the list is there, with no element).
fn list_levels(lengths: impl Iterator<Item = usize>) -> (Vec<i16>, Vec<i16>) {
    let (mut def, mut rep) = (Vec::new(), Vec::new());
    for n in lengths {
        if n == 0 {
            def.push(1);
            rep.push(0);
        }
        for i in 0..n {
            def.push(3);
            rep.push(if i == 0 { 0 } else { 1 });
        }
    }
    (def, rep)
}

fn write_column(w: &mut SerializedColumnWriter<'_>, c: &Column) -> Result<(), ParquetError> {
    let ones = |n: usize| vec![1i16; n];
    let bytes = |s: &[String]| -> Vec<ByteArray> {
        s.iter()
            .map(|s| ByteArray::from(s.as_bytes().to_vec()))
            .collect()
    };
    match c {
        Column::I64(v) => w
            .typed::<Int64Type>()
            .write_batch(v, Some(&ones(v.len())), None),
        Column::F32(v) => w
            .typed::<FloatType>()
            .write_batch(v, Some(&ones(v.len())), None),
        Column::F64(v) => w
            .typed::<DoubleType>()
            .write_batch(v, Some(&ones(v.len())), None),
        Column::Bool(v) => w
            .typed::<BoolType>()
            .write_batch(v, Some(&ones(v.len())), None),
        Column::Str(v) => {
            w.typed::<ByteArrayType>()
                .write_batch(&bytes(v), Some(&ones(v.len())), None)
        }
        Column::F32Rows { width, values } => {
            let (def, rep) = list_levels(std::iter::repeat_n(*width, c.rows()));
            w.typed::<FloatType>()
                .write_batch(values, Some(&def), Some(&rep))
        }
        Column::F64Lists(rows) => {
            let (def, rep) = list_levels(rows.iter().map(Vec::len));
            let values: Vec<f64> = rows.concat();
            w.typed::<DoubleType>()
                .write_batch(&values, Some(&def), Some(&rep))
        }
        Column::I64Lists(rows) => {
            let (def, rep) = list_levels(rows.iter().map(Vec::len));
            let values: Vec<i64> = rows.concat();
            w.typed::<Int64Type>()
                .write_batch(&values, Some(&def), Some(&rep))
        }
        Column::StrLists(rows) => {
            let (def, rep) = list_levels(rows.iter().map(Vec::len));
            w.typed::<ByteArrayType>()
                .write_batch(&bytes(&rows.concat()), Some(&def), Some(&rep))
        }
    }
    .map(drop)
}

#[cfg(test)]
mod tests {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    use super::*;

    fn sample() -> Table {
        Table::new()
            .column("index", Column::I64(vec![0, 1, 2]))
            .column("timestamp", Column::F32(vec![0.0, 0.5, 1.0]))
            .column(
                "observation.state",
                Column::F32Rows {
                    width: 2,
                    values: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
                },
            )
            .column(
                "tasks",
                Column::StrLists(vec![vec!["a".into()], vec![], vec!["b".into(), "c".into()]]),
            )
            .column("ok", Column::Bool(vec![true, false, true]))
            .metadata("k", "v".into())
    }

    #[test]
    fn a_table_reads_back_row_by_row_with_its_schema_and_metadata() {
        let mut file = tempfile::tempfile().unwrap();
        sample().write(&mut file).unwrap();
        let reader = SerializedFileReader::new(file).unwrap();
        let meta = reader.metadata().file_metadata();
        assert_eq!(meta.num_rows(), 3);
        let kv = meta.key_value_metadata().unwrap();
        assert_eq!(kv[0].key, "k");
        let rows: Vec<_> = reader
            .get_row_iter(None)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        let cols: Vec<_> = rows[2].get_column_iter().collect();
        assert_eq!(cols[0].0, "index");
        assert_eq!(cols[0].1, &Field::Long(2));
        assert_eq!(cols[1].1, &Field::Float(1.0));
        let Field::ListInternal(state) = cols[2].1 else {
            panic!("{:?}", cols[2].1)
        };
        assert_eq!(state.elements(), &[Field::Float(5.0), Field::Float(6.0)]);
        let Field::ListInternal(tasks) = rows[1].get_column_iter().nth(3).unwrap().1 else {
            panic!()
        };
        assert!(tasks.elements().is_empty());
        assert_eq!(cols[4].1, &Field::Bool(true));
    }

    #[test]
    fn ragged_columns_are_refused() {
        let t = sample().column("short", Column::I64(vec![1]));
        let e = t.write(Vec::new()).unwrap_err().to_string();
        assert!(e.contains("short has 1 rows"), "{e}");
        let t = Table::new().column(
            "x",
            Column::F32Rows {
                width: 2,
                values: vec![1.0; 3],
            },
        );
        assert!(t.write(Vec::new()).is_err());
    }
}
