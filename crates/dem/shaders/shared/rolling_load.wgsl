// The load the contact kernels gather per particle and the integrators
// read, in `load` (declared by each kernel), 2 vec4s a particle, 3 with
// RELATIVE_SPIN (`RollingModel::load_vec4s` sizes the buffer):
//   load[base]     = (force xyz, constant-torque braking magnitude B)
//   load[base + 1] = (torque xyz, 0)
//   load[base + 2] = (sum over contacts of b_c x the partner's spin, 0),
//                    only with RELATIVE_SPIN
// B = sum of b_c = mu_r F_n R_i over the particle's contacts.
//
// RELATIVE_SPIN (set when the pipelines are built): constant-torque rolling
// friction brakes the spin relative to the partners (dem-physics.md section
// 2), so that a particle carried by a turning bucket, or riding a partner
// that turns with it, is not braked against the rotation they share. The
// integrator brakes, by B, the spin relative to the b-weighted mean of the
// partners' spins (a turning mesh's spin, a plane's zero), and at most stops
// that relative spin. With one partner, or partners that turn alike, this is
// each contact's torque along its own relative spin; against still partners
// it is the own-spin model exactly. Without RELATIVE_SPIN (the model
// `constant_torque_own_spin`, and EPSD) the third vec4 is not there.
override RELATIVE_SPIN: bool = false;
// CDT (LIGGGHTS' cdt, set with the pipelines too): each contact adds its
// rolling torque to the torque (contact_law.wgsl's rolling_cdt), and B stays
// zero, so the integrators brake nothing of their own.
override CDT: bool = false;

fn load_base(i: u32) -> u32 {
    return select(2u, 3u, RELATIVE_SPIN) * i;
}

// The spin the brake is taken against: the partners' b-weighted mean spin,
// or zero (own spin). `braking` is B, load[base].w.
fn rolling_reference_spin(base: u32, braking: f32) -> vec3<f32> {
    if (RELATIVE_SPIN && braking > 0.0) {
        return load[base + 2u].xyz / braking;
    }
    return vec3<f32>(0.0);
}
