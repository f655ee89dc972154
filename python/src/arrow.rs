//! Tables to Python: a broth `DataFrame` offered to polars through the
//! Arrow C stream interface (the Arrow PyCapsule protocol), so polars takes
//! the columns' buffers as they are, without a copy.
//!
//! `polars.DataFrame(obj)` reads any object with an `__arrow_c_stream__`
//! method; [`ArrowTable`] is that object, good for one read. The stream's
//! batches are the frame's chunks as Arrow struct arrays, at polars'
//! newest Arrow level (strings as string views), which is what the Python
//! polars keeps in memory too.

use broth::output::DataFrame;
use polars::prelude::{ArrowDataType, ArrowField, CompatLevel};
use polars_arrow::array::{Array, StructArray};
use polars_arrow::ffi::{ArrowArrayStream, export_iterator};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::PyCapsule;
use std::sync::Mutex;

/// A table waiting to be read by polars, once (an Arrow C stream producer).
#[pyclass(module = "broth._broth", name = "_ArrowTable", frozen)]
pub struct ArrowTable {
    frame: Mutex<Option<DataFrame>>,
}

#[pymethods]
impl ArrowTable {
    /// The table as an Arrow C stream in a PyCapsule (the Arrow PyCapsule
    /// protocol). `requested_schema` is ignored: the table has one form.
    #[pyo3(signature = (requested_schema = None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        let frame = self
            .frame
            .lock()
            .map_err(|_| PyRuntimeError::new_err("the table's lock is poisoned"))?
            .take()
            .ok_or_else(|| PyRuntimeError::new_err("this table was read already"))?;
        PyCapsule::new_with_value(py, stream(frame), c"arrow_array_stream")
    }
}

/// The frame's chunks as a stream of Arrow struct arrays.
fn stream(mut frame: DataFrame) -> ArrowArrayStream {
    frame.rechunk_mut();
    let level = CompatLevel::newest();
    let fields: Vec<ArrowField> = frame
        .columns()
        .iter()
        .map(|c| c.field().to_arrow(level))
        .collect();
    let dtype = ArrowDataType::Struct(fields);
    let batches: Vec<_> = frame
        .iter_chunks(level, false)
        .map(|batch| {
            let height = batch.height();
            let array = StructArray::new(dtype.clone(), height, batch.into_arrays(), None);
            Ok(Box::new(array) as Box<dyn Array>)
        })
        .collect();
    export_iterator(
        Box::new(batches.into_iter()),
        ArrowField::new("".into(), dtype, false),
    )
}

/// The frame as a `polars.DataFrame`.
pub fn to_polars<'py>(py: Python<'py>, frame: DataFrame) -> PyResult<Bound<'py, PyAny>> {
    let polars = py.import("polars")?;
    if frame.width() == 0 {
        // An Arrow struct needs a field; a table without columns has none.
        return polars.getattr("DataFrame")?.call0();
    }
    let table = Bound::new(
        py,
        ArrowTable {
            frame: Mutex::new(Some(frame)),
        },
    )?;
    polars.getattr("DataFrame")?.call1((table,))
}
