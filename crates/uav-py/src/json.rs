//! JSON values across the boundary: Python's `json` module parses what serde writes, so
//! numbers, nesting and key order come through exactly as the Rust side made them.

use pyo3::prelude::*;

/// `v` as Python objects (dict, list, str, int, float, bool, None).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (v.to_string(),))
}
