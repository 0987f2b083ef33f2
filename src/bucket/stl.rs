//! STL buckets are read by the scene's STL reader (binary and ASCII,
//! identical vertices merged, a zero-area triangle refused with its index).

use super::BucketError;
use glam::DVec3;

/// Parse STL bytes into shared vertices and triangles (see
/// `scene::mesh::stl_triangles`): binary by the size rule (84 + 50 n bytes),
/// otherwise ASCII `facet ... vertex x y z ... endfacet`.
pub fn parse_stl(bytes: &[u8]) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), BucketError> {
    let (vertices, triangles) =
        crate::scene::mesh::stl_triangles(bytes).map_err(BucketError::Stl)?;
    if vertices.iter().flatten().any(|x| !x.is_finite()) {
        return Err(BucketError::Stl("non-finite vertex".into()));
    }
    Ok((
        vertices.into_iter().map(DVec3::from_array).collect(),
        triangles,
    ))
}
