//! A whole [`SensorTable`] as one Arrow record batch, its value vectors moved into the
//! Arrow buffers without a copy: what the Python package hands to pyarrow through the
//! Arrow C data interface (`Dataset.table(sensor)`).

use std::sync::Arc;

use arrow_array::{
    ArrayRef, BinaryArray, DictionaryArray, FixedSizeListArray, Float32Array, Int32Array,
    Int64Array, RecordBatch, StringArray, UInt32Array,
};
use arrow_schema::{DataType, Field, Schema};

use super::SensorTable;
use crate::error::{Error, Result};

impl SensorTable {
    /// The table as one record batch with the shard's columns ([`SensorTable::schema`]),
    /// except `recording`, which is dictionary-encoded (one value per recording, an
    /// `int32` key per row). Stamps, channels and lists are moved, not copied; images
    /// are copied into a binary column.
    pub fn into_batch(self) -> Result<RecordBatch> {
        let kind = self.kind;
        let internal = |m: String| Error::Internal(format!("{kind} table as Arrow: {m}"));
        let mut fields: Vec<Field> = self
            .schema()
            .fields()
            .iter()
            .map(|f| f.as_ref().clone())
            .collect();
        fields[0] = Field::new_dictionary("recording", DataType::Int32, DataType::Utf8, false);
        let mut keys = Vec::with_capacity(self.t_ns.len());
        for (k, rec) in self.recordings.iter().enumerate() {
            keys.resize(keys.len() + rec.rows.len(), k as i32);
        }
        let ids = StringArray::from_iter_values(self.recordings.iter().map(|r| &r.id));
        let recording = DictionaryArray::try_new(Int32Array::from(keys), Arc::new(ids))
            .map_err(|e| internal(e.to_string()))?;
        let mut columns: Vec<ArrayRef> =
            vec![Arc::new(recording), Arc::new(Int64Array::from(self.t_ns))];
        for ch in self.channels {
            columns.push(Arc::new(Float32Array::from(ch)));
        }
        for list in self.lists {
            let item = Arc::new(Field::new("item", DataType::Float32, false));
            let values = Arc::new(Float32Array::from(list.values));
            let array = FixedSizeListArray::try_new(item, list.width as i32, values, None)
                .map_err(|e| internal(format!("list `{}`: {e}", list.name)))?;
            columns.push(Arc::new(array));
        }
        if let Some(img) = self.images {
            let data: BinaryArray = (0..img.len()).map(|r| Some(img.data(r))).collect();
            columns.push(Arc::new(data));
            columns.push(Arc::new(UInt32Array::from(img.width)));
            columns.push(Arc::new(UInt32Array::from(img.height)));
            columns.push(Arc::new(StringArray::from_iter_values(img.format)));
        }
        RecordBatch::try_new(Arc::new(Schema::new(fields)), columns)
            .map_err(|e| internal(e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::types::Int32Type;

    #[test]
    fn a_table_becomes_one_batch_with_its_values() {
        let t = crate::shards::tests::sample_table();
        let batch = t.clone().into_batch().unwrap();
        assert_eq!(batch.num_rows(), 3);
        let schema = batch.schema();
        let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        assert_eq!(
            names,
            [
                "recording",
                "t_ns",
                "integration_ms",
                "values",
                "data",
                "width",
                "height",
                "format"
            ]
        );
        let rec = batch.column(0).as_any();
        let rec = rec.downcast_ref::<DictionaryArray<Int32Type>>().unwrap();
        assert_eq!(rec.keys().values().to_vec(), [0, 0, 1]);
        let ch = batch.column(2).as_any().downcast_ref::<Float32Array>();
        assert_eq!(ch.unwrap().values().to_vec(), t.channels[0]);
        let list = batch
            .column(3)
            .as_any()
            .downcast_ref::<FixedSizeListArray>();
        let values = list
            .unwrap()
            .values()
            .as_any()
            .downcast_ref::<Float32Array>();
        assert_eq!(values.unwrap().values().to_vec(), t.lists[0].values);
    }
}
