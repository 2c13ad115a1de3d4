//! Arrow tables between Rust and pyarrow through the Arrow C stream interface: an
//! [`ArrowStream`] hands record batches to `pyarrow.table(...)` (`__arrow_c_stream__`,
//! a PyCapsule named `arrow_array_stream`) with their buffers shared, not copied; and
//! [`import`] reads any object that offers `__arrow_c_stream__` (a pyarrow table, a
//! polars frame) as record batches.

use std::ffi::CStr;
use std::sync::Mutex;

use arrow_array::ffi_stream::{FFI_ArrowArrayStream, RecordBatchStreamReader};
use arrow_array::{RecordBatch, RecordBatchIterator, RecordBatchReader};
use arrow_schema::SchemaRef;
use pyo3::prelude::*;
use pyo3::types::PyCapsule;

use crate::errors::Error;

/// Name of a stream capsule in the Arrow PyCapsule interface.
const STREAM: &CStr = c"arrow_array_stream";

/// A C stream struct that may move to another thread: the consumer (pyarrow) takes it
/// over, and its producer side ([`FFI_ArrowArrayStream::new`]) holds only `Send` readers.
#[repr(transparent)]
struct SendStream(FFI_ArrowArrayStream);

// SAFETY: the stream's private data is a boxed `RecordBatchReader + Send`; the struct
// holds no thread-bound state, and the Arrow C stream interface lets its consumer call it
// from any one thread at a time.
unsafe impl Send for SendStream {}

/// Record batches offered once to a consumer of the Arrow PyCapsule interface
/// (`pyarrow.table(stream)`): the buffers move to it without a copy.
#[pyclass(module = "terrabench._native")]
pub struct ArrowStream {
    schema: SchemaRef,
    batches: Mutex<Option<Vec<RecordBatch>>>,
}

impl ArrowStream {
    /// A stream of `batches`, all of `schema`.
    pub fn new(schema: SchemaRef, batches: Vec<RecordBatch>) -> ArrowStream {
        ArrowStream {
            schema,
            batches: Mutex::new(Some(batches)),
        }
    }
}

#[pymethods]
impl ArrowStream {
    /// The batches as an `arrow_array_stream` capsule; a stream is consumed once.
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        // The schema is the table's own; a requested cast is the consumer's to do.
        let _ = requested_schema;
        let batches = self
            .batches
            .lock()
            .map_err(|_| Error::new_err("Arrow stream lock poisoned"))?
            .take()
            .ok_or_else(|| Error::new_err("this Arrow stream was consumed already"))?;
        let reader = RecordBatchIterator::new(batches.into_iter().map(Ok), self.schema.clone());
        let stream = FFI_ArrowArrayStream::new(Box::new(reader));
        PyCapsule::new_with_value(py, SendStream(stream), STREAM)
    }
}

/// The record batches and schema of `obj`, any object with `__arrow_c_stream__`.
pub fn import(obj: &Bound<'_, PyAny>) -> PyResult<(SchemaRef, Vec<RecordBatch>)> {
    if !obj.hasattr("__arrow_c_stream__")? {
        return Err(Error::new_err(
            "expected an Arrow table (pyarrow.Table, or anything with __arrow_c_stream__)",
        ));
    }
    let capsule = obj.call_method0("__arrow_c_stream__")?;
    let capsule = capsule.cast::<PyCapsule>()?;
    let ptr = capsule.pointer_checked(Some(STREAM))?;
    // SAFETY: a capsule named `arrow_array_stream` holds an `ArrowArrayStream` struct (the
    // Arrow PyCapsule interface); `from_raw` moves it out and marks the capsule's copy
    // released, so the capsule's destructor does not release it again.
    let reader = unsafe { RecordBatchStreamReader::from_raw(ptr.as_ptr().cast()) }
        .map_err(|e| Error::new_err(format!("reading the Arrow stream: {e}")))?;
    let schema = reader.schema();
    let batches = reader
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Error::new_err(format!("reading the Arrow stream: {e}")))?;
    Ok((schema, batches))
}
