mod common;
use common::*;
use glam::DVec3;

#[test]
fn a_sphere_falls_and_rests_on_a_plane() {
    let ctx = context();
    let mut bed = Bed::new(vec![sphere(DVec3::new(0.0, 0.0, 0.01), DVec3::ZERO, 0.003)]);
    bed.planes.push(plane(DVec3::ZERO, DVec3::Z, 1));
    let mut world = bed.world(&ctx);
    world.advance(20_000).unwrap();
    let p = world.read_particles().unwrap()[0];
    eprintln!("{p:?} stats {:?}", world.stats());
    assert!((p.position.z - 0.003).abs() < 1e-4, "z = {}", p.position.z);
    assert!(p.velocity.length() < 1e-3);
}
