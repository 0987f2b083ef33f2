// One workgroup, at list builds: the particles wall_candidates flagged as near
// a wall, listed in ascending index order (a deterministic compaction: each
// thread takes a contiguous block of flags and a scan of the block counts
// places them), and wall_forces' indirect dispatch over that list.
#import types

const LIST_WG: u32 = 256u;

@group(0) @binding(0) var<uniform> params: SimParams;
@group(0) @binding(1) var<storage, read_write> control: array<Control>;
@group(0) @binding(2) var<storage, read> wall_flag: array<u32>;
@group(0) @binding(3) var<storage, read_write> wall_particles: array<u32>;
@group(0) @binding(4) var<storage, read_write> wall_args: array<u32>;
@group(0) @binding(5) var<storage, read_write> worlds: array<WorldStep>;

var<workgroup> block_start: array<u32, 256>;
var<workgroup> groups_before: u32;

// Each world in turn lists its own particles in its own part of the list
// (from w N), its workgroups of wall_forces following the worlds' before
// it, so a world's list and its workgroups' sums do not depend on the
// others'.
@compute @workgroup_size(256)
fn main(@builtin(local_invocation_index) lid: u32) {
    let n = params.n_particles / WORLDS;
    for (var w = 0u; w < WORLDS; w++) {
        let base = w * n;
        let per = (n + LIST_WG - 1u) / LIST_WG;
        let begin = min(lid * per, n);
        let end = min(begin + per, n);
        var flagged = 0u;
        for (var i = begin; i < end; i++) {
            flagged += wall_flag[base + i];
        }
        block_start[lid] = flagged;
        workgroupBarrier();
        if (lid == 0u) {
            var total = 0u;
            for (var b = 0u; b < LIST_WG; b++) {
                let c = block_start[b];
                block_start[b] = total;
                total += c;
            }
            let groups = (total + WG - 1u) / WG;
            control[w].wall_particle_count = total;
            control[w].wall_group_count = groups;
            worlds[w].wall_group_start = groups_before;
            groups_before += groups;
        }
        workgroupBarrier();
        var at = block_start[lid];
        for (var i = begin; i < end; i++) {
            if (wall_flag[base + i] != 0u) {
                wall_particles[base + at] = base + i;
                at++;
            }
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        let groups = groups_before;
        // a 2-D dispatch past 65,535 workgroups (see linear_index)
        let x = min(groups, 65535u);
        wall_args[0] = x;
        wall_args[1] = select(0u, (groups + x - 1u) / max(x, 1u), groups > 0u);
        wall_args[2] = select(0u, 1u, groups > 0u);
    }
}
