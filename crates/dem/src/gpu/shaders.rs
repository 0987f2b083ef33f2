//! The WGSL sources and the one include mechanism: a line `#import name`
//! pastes `shaders/shared/name.wgsl` once (imports are followed recursively,
//! each file at most once). Nothing else is substituted.

use crate::error::EngineError;

macro_rules! wgsl {
    ($($name:literal => $path:literal),* $(,)?) => {
        &[$(($name, include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/", $path)))),*]
    };
}

/// Shared WGSL, by import name.
pub const SHARED: &[(&str, &str)] = wgsl! {
    "types" => "shared/types.wgsl",
    "grid" => "shared/grid.wgsl",
    "periodic" => "shared/periodic.wgsl",
    "contact_law" => "shared/contact_law.wgsl",
    "pair_history" => "shared/pair_history.wgsl",
    "rolling_load" => "shared/rolling_load.wgsl",
    "step_begin_body" => "shared/step_begin_body.wgsl",
    "step_end_body" => "shared/step_end_body.wgsl",
    "view" => "shared/view.wgsl",
    "tri_bins" => "shared/tri_bins.wgsl",
};

/// One kernel per file, entry point `main`.
pub const KERNELS: &[(&str, &str)] = wgsl! {
    "step_begin" => "step_begin.wgsl",
    "mesh_ref" => "mesh_ref.wgsl",
    "grid_clear" => "grid_clear.wgsl",
    "grid_count" => "grid_count.wgsl",
    "scan_blocks" => "scan_blocks.wgsl",
    "scan_add" => "scan_add.wgsl",
    "grid_scatter" => "grid_scatter.wgsl",
    "grid_cell_sort" => "grid_cell_sort.wgsl",
    "reorder_gather" => "reorder_gather.wgsl",
    "reorder_commit" => "reorder_commit.wgsl",
    "neighbour_build" => "neighbour_build.wgsl",
    "tri_bin_clear" => "tri_bin_clear.wgsl",
    "tri_bin_count" => "tri_bin_count.wgsl",
    "tri_bin_scan" => "tri_bin_scan.wgsl",
    "tri_bin_scatter" => "tri_bin_scatter.wgsl",
    "tri_bin_sort" => "tri_bin_sort.wgsl",
    "wall_candidates" => "wall_candidates.wgsl",
    "wall_list" => "wall_list.wgsl",
    "contact_forces" => "contact_forces.wgsl",
    "wall_forces" => "wall_forces.wgsl",
    "integrate" => "integrate.wgsl",
    "clump_step" => "clump_step.wgsl",
    "step_end" => "step_end.wgsl",
    "step_turn" => "step_turn.wgsl",
};

/// Render shaders (one per file under `shaders/render/`, entry points
/// `vs_main` and `fs_main`), used by the off-screen snapshots.
pub const RENDER: &[(&str, &str)] = wgsl! {
    "discs" => "render/discs.wgsl",
    "outlines" => "render/outlines.wgsl",
};

/// The source of kernel `name` with its imports resolved.
pub fn compose(name: &str) -> Result<String, EngineError> {
    compose_from(KERNELS, "kernel", name)
}

/// The source of render shader `name` with its imports resolved.
pub fn compose_render(name: &str) -> Result<String, EngineError> {
    compose_from(RENDER, "render shader", name)
}

fn compose_from(table: &[(&str, &str)], what: &str, name: &str) -> Result<String, EngineError> {
    let (_, src) = table
        .iter()
        .find(|(n, _)| *n == name)
        .ok_or_else(|| EngineError::Shader {
            name: name.into(),
            message: format!("no such {what}"),
        })?;
    let mut out = String::new();
    let mut seen = Vec::new();
    expand(name, src, &mut seen, &mut out)?;
    Ok(out)
}

fn expand(
    from: &str,
    src: &str,
    seen: &mut Vec<String>,
    out: &mut String,
) -> Result<(), EngineError> {
    for line in src.lines() {
        if let Some(rest) = line.trim_start().strip_prefix("#import") {
            let import = rest.trim();
            if seen.iter().any(|s| s == import) {
                continue;
            }
            let (_, shared) =
                SHARED
                    .iter()
                    .find(|(n, _)| *n == import)
                    .ok_or_else(|| EngineError::Shader {
                        name: from.into(),
                        message: format!("#import {import}: no shaders/shared/{import}.wgsl"),
                    })?;
            seen.push(import.to_string());
            expand(import, shared, seen, out)?;
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    Ok(())
}

/// Parse and validate a kernel with naga (no adapter needed).
pub fn validate(name: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), EngineError> {
    validate_source(name, &compose(name)?, &format!("shaders/{name}.wgsl"))
}

/// Parse and validate a render shader with naga (no adapter needed).
pub fn validate_render(name: &str) -> Result<(naga::Module, naga::valid::ModuleInfo), EngineError> {
    validate_source(
        name,
        &compose_render(name)?,
        &format!("shaders/render/{name}.wgsl"),
    )
}

fn validate_source(
    name: &str,
    source: &str,
    path: &str,
) -> Result<(naga::Module, naga::valid::ModuleInfo), EngineError> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| EngineError::Shader {
        name: name.into(),
        message: e.emit_to_string_with_path(source, path),
    })?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| EngineError::Shader {
        name: name.into(),
        message: e.emit_to_string_with_path(source, path),
    })?;
    Ok((module, info))
}

/// How a kernel's global is bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    Uniform,
    StorageRead,
    StorageReadWrite,
}

/// A global of group 0 as declared in the WGSL: the host binds buffers to
/// kernels by these names, so the binding numbers live in one place only.
#[derive(Clone, Debug)]
pub struct Binding {
    pub binding: u32,
    pub name: String,
    pub kind: BindingKind,
}

/// The bindings a kernel declares, in binding order.
pub fn reflect_bindings(name: &str, module: &naga::Module) -> Result<Vec<Binding>, EngineError> {
    let mut out = Vec::new();
    for (_, var) in module.global_variables.iter() {
        let Some(rb) = &var.binding else { continue };
        let kind = match var.space {
            naga::AddressSpace::Uniform => BindingKind::Uniform,
            naga::AddressSpace::Storage { access } => {
                if access.contains(naga::StorageAccess::STORE) {
                    BindingKind::StorageReadWrite
                } else {
                    BindingKind::StorageRead
                }
            }
            other => {
                return Err(EngineError::Shader {
                    name: name.into(),
                    message: format!("unsupported binding space {other:?}"),
                });
            }
        };
        if rb.group != 0 {
            return Err(EngineError::Shader {
                name: name.into(),
                message: "only @group(0) is used".into(),
            });
        }
        out.push(Binding {
            binding: rb.binding,
            name: var.name.clone().unwrap_or_default(),
            kind,
        });
    }
    out.sort_by_key(|b| b.binding);
    Ok(out)
}
