// The pair-contact histories: per original id, CONTACT_SLOTS slots of
// history_width vec4s (spring xyz and the partner's original id as
// f32 bits in w; then the EPSD rolling moment). One table, unless it would
// outgrow a storage binding (lavapipe's 128 MiB: past 524,288 particles
// under constant torque): then slots HALF_SLOTS and up live in a second
// table, contact_hist_hi. SPLIT_HISTORY is set when the pipelines are
// built, so without it the branch is gone (and contact_hist_hi is a
// placeholder of one element).
#import types

@group(0) @binding(14) var<storage, read_write> contact_hist: array<vec4<f32>>;
@group(0) @binding(15) var<storage, read_write> contact_hist_hi: array<vec4<f32>>;

override SPLIT_HISTORY: bool = false;
// The rolling model, set with the pipelines too: false constant torque,
// true elastic-plastic spring-dashpot (a moment a slot: two vec4s).
override EPSD: bool = false;
const HALF_SLOTS: u32 = CONTACT_SLOTS / 2u;

// Where element k of particle `orig`'s slot `slot` is, in its table. (The
// width from EPSD, not from params: a constant folds into the index.)
fn pair_hist_at(orig: u32, slot: u32, k: u32) -> u32 {
    let hw = select(1u, 2u, EPSD);
    if (SPLIT_HISTORY) {
        return (orig * HALF_SLOTS + slot % HALF_SLOTS) * hw + k;
    }
    return (orig * CONTACT_SLOTS + slot) * hw + k;
}

fn pair_hist_load(orig: u32, slot: u32, k: u32) -> vec4<f32> {
    let at = pair_hist_at(orig, slot, k);
    if (SPLIT_HISTORY && slot >= HALF_SLOTS) {
        return contact_hist_hi[at];
    }
    return contact_hist[at];
}

fn pair_hist_store(orig: u32, slot: u32, k: u32, value: vec4<f32>) {
    let at = pair_hist_at(orig, slot, k);
    if (SPLIT_HISTORY && slot >= HALF_SLOTS) {
        contact_hist_hi[at] = value;
    } else {
        contact_hist[at] = value;
    }
}
