use super::IoError;

/// Storage type of a property, as named in PLY.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScalarType {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl ScalarType {
    pub fn size(self) -> usize {
        match self {
            ScalarType::I8 | ScalarType::U8 => 1,
            ScalarType::I16 | ScalarType::U16 => 2,
            ScalarType::I32 | ScalarType::U32 | ScalarType::F32 => 4,
            ScalarType::F64 => 8,
        }
    }

    pub fn ply_name(self) -> &'static str {
        match self {
            ScalarType::I8 => "char",
            ScalarType::U8 => "uchar",
            ScalarType::I16 => "short",
            ScalarType::U16 => "ushort",
            ScalarType::I32 => "int",
            ScalarType::U32 => "uint",
            ScalarType::F32 => "float",
            ScalarType::F64 => "double",
        }
    }

    pub fn from_ply_name(s: &str) -> Option<ScalarType> {
        Some(match s {
            "char" | "int8" => ScalarType::I8,
            "uchar" | "uint8" => ScalarType::U8,
            "short" | "int16" => ScalarType::I16,
            "ushort" | "uint16" => ScalarType::U16,
            "int" | "int32" => ScalarType::I32,
            "uint" | "uint32" => ScalarType::U32,
            "float" | "float32" => ScalarType::F32,
            "double" | "float64" => ScalarType::F64,
            _ => return None,
        })
    }

    pub fn is_integer(self) -> bool {
        !matches!(self, ScalarType::F32 | ScalarType::F64)
    }
}

/// One named scalar per vertex or per face. Values are held as f64, which
/// represents every PLY scalar type exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct Property {
    pub name: String,
    pub ty: ScalarType,
    pub values: Vec<f64>,
}

impl Property {
    pub fn new(name: impl Into<String>, ty: ScalarType, values: Vec<f64>) -> Self {
        Property {
            name: name.into(),
            ty,
            values,
        }
    }
}

/// Per-vertex and per-face properties of a mesh file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Attributes {
    pub vertex: Vec<Property>,
    pub face: Vec<Property>,
}

impl Attributes {
    pub fn vertex_property(&self, name: &str) -> Option<&Property> {
        self.vertex.iter().find(|p| p.name == name)
    }

    pub fn face_property(&self, name: &str) -> Option<&Property> {
        self.face.iter().find(|p| p.name == name)
    }

    pub(crate) fn check_lengths(&self, nv: usize, nf: usize) -> Result<(), IoError> {
        for (props, n, what) in [(&self.vertex, nv, "vertex"), (&self.face, nf, "face")] {
            for p in props {
                if p.values.len() != n {
                    return Err(IoError::parse(
                        "attributes",
                        "",
                        format!(
                            "{what} property '{}' has {} values for {n} {what}s",
                            p.name,
                            p.values.len()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Face properties per source polygon → per triangle.
    pub(crate) fn for_triangles(mut self, face_origin: &[u32]) -> Attributes {
        for p in &mut self.face {
            p.values = face_origin.iter().map(|&o| p.values[o as usize]).collect();
        }
        self
    }
}
