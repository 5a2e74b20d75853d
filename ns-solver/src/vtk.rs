//! Legacy VTK writer (`STRUCTURED_POINTS`, ASCII) for cell-centred fields; ParaView opens it.

use std::io::{BufWriter, Write};
use std::path::Path;

/// Writes cell data `fields` (name, values `j * nx + i`) of an `nx × ny` grid with origin
/// `(x0, y0)` and spacing `(hx, hy)`, plus the vector `velocity` built from the fields named
/// `u` and `v` if both are present.
pub fn write_cell_fields(
    path: &Path,
    title: &str,
    nx: usize,
    ny: usize,
    origin: [f64; 2],
    spacing: [f64; 2],
    fields: &[(&str, &[f64])],
) -> std::io::Result<()> {
    let mut w = BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "# vtk DataFile Version 3.0")?;
    writeln!(w, "{}", title.replace('\n', " "))?;
    writeln!(w, "ASCII")?;
    writeln!(w, "DATASET STRUCTURED_POINTS")?;
    writeln!(w, "DIMENSIONS {} {} 1", nx + 1, ny + 1)?;
    writeln!(w, "ORIGIN {} {} 0", origin[0], origin[1])?;
    writeln!(w, "SPACING {} {} 1", spacing[0], spacing[1])?;
    writeln!(w, "CELL_DATA {}", nx * ny)?;
    for (name, data) in fields {
        writeln!(w, "SCALARS {name} double 1")?;
        writeln!(w, "LOOKUP_TABLE default")?;
        for x in data.iter() {
            writeln!(w, "{x:e}")?;
        }
    }
    let find = |n: &str| fields.iter().find(|f| f.0 == n).map(|f| f.1);
    if let (Some(u), Some(v)) = (find("u"), find("v")) {
        writeln!(w, "VECTORS velocity double")?;
        for (a, b) in u.iter().zip(v) {
            writeln!(w, "{a:e} {b:e} 0")?;
        }
    }
    w.flush()
}
