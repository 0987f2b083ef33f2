//! Shader checks that need no adapter: every kernel parses and validates
//! with naga, every WGSL file is registered, every kernel's bindings name a
//! buffer of the world's table, and the host mirrors of the GPU structs have
//! the WGSL layout.

use dem::engine::BufferId;
use dem::gpu::scan;
use dem::gpu::shaders::{
    BindingKind, KERNELS, RENDER, SHARED, compose, compose_render, reflect_bindings, validate,
    validate_render,
};
use dem::gpu::types::*;
use std::collections::BTreeSet;

#[test]
fn every_kernel_validates_with_naga() {
    let mut failures = Vec::new();
    for (name, _) in KERNELS {
        if let Err(e) = validate(name) {
            failures.push(e.to_string());
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_wgsl_file_is_registered() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/shaders");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
            assert!(
                KERNELS.iter().any(|(n, _)| *n == stem),
                "{stem}.wgsl is not in gpu::shaders::KERNELS"
            );
        }
    }
    for entry in std::fs::read_dir(format!("{dir}/shared")).unwrap() {
        let stem = entry
            .unwrap()
            .path()
            .file_stem()
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        assert!(
            SHARED.iter().any(|(n, _)| *n == stem),
            "shared/{stem}.wgsl is not in gpu::shaders::SHARED"
        );
    }
}

/// A world binds its kernels by their reflected binding names: each must be
/// a buffer of the table (the uniform one only `params`), and the prefix
/// scan's kernels only its own level buffers; and every buffer of the table
/// is bound by some kernel (the staging buffers, which only the host
/// touches, are not in it). A misspelt binding fails here rather than when
/// a world is built.
#[test]
fn every_kernel_binding_names_a_buffer_of_the_table() {
    let mut failures = Vec::new();
    let mut bound = BTreeSet::new();
    for (kernel, _) in KERNELS {
        let (module, _) = validate(kernel).unwrap_or_else(|e| panic!("{e}"));
        let bindings = reflect_bindings(kernel, &module).unwrap_or_else(|e| panic!("{e}"));
        for b in bindings {
            if scan::KERNELS.contains(kernel) {
                if !scan::BINDINGS.contains(&b.name.as_str()) {
                    failures.push(format!(
                        "{kernel}.wgsl binds '{}', which the prefix scan does not bind",
                        b.name
                    ));
                }
                continue;
            }
            let Some(id) = BufferId::from_name(&b.name) else {
                failures.push(format!(
                    "{kernel}.wgsl binds '{}', which is no engine::BufferId",
                    b.name
                ));
                continue;
            };
            if (b.kind == BindingKind::Uniform) != (id == BufferId::Params) {
                failures.push(format!(
                    "{kernel}.wgsl binds '{}' as {:?}; only 'params' is a uniform buffer",
                    b.name, b.kind
                ));
            }
            bound.insert(id);
        }
    }
    for id in BufferId::ALL {
        if !bound.contains(id) {
            failures.push(format!(
                "buffer '{}' ({id:?}) is bound by no kernel",
                id.name()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn imports_are_pasted_once() {
    let src = compose("contact_forces").unwrap();
    assert_eq!(src.matches("struct SimParams").count(), 1);
    assert!(!src.contains("#import"));
}

fn check_layout<T: GpuLayout>() {
    // The shared types are the same in every kernel; one that imports them will do.
    let types = compose("step_begin").unwrap();
    let module = naga::front::wgsl::parse_str(&types).unwrap();
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(T::WGSL_NAME))
        .unwrap_or_else(|| panic!("struct {} not found in the WGSL", T::WGSL_NAME));
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{} is not a struct", T::WGSL_NAME)
    };
    assert_eq!(
        *span as usize,
        std::mem::size_of::<T>(),
        "size of {}",
        T::WGSL_NAME
    );
    assert_eq!(layouter[handle].size as usize, std::mem::size_of::<T>());
    let rust = T::field_offsets();
    assert_eq!(members.len(), rust.len(), "field count of {}", T::WGSL_NAME);
    for (m, (name, offset)) in members.iter().zip(rust) {
        assert_eq!(
            m.name.as_deref(),
            Some(name),
            "field order of {}",
            T::WGSL_NAME
        );
        assert_eq!(
            m.offset as usize,
            offset,
            "offset of {}.{name}",
            T::WGSL_NAME
        );
    }
}

#[test]
fn host_structs_match_the_wgsl_layout() {
    check_layout::<SimParams>();
    check_layout::<PairParams>();
    check_layout::<Plane>();
    check_layout::<MeshInfo>();
    check_layout::<MeshPose>();
    check_layout::<Control>();
    check_layout::<WorldStep>();
    check_layout::<ScanParams>();
}

#[test]
fn host_constants_match_the_wgsl() {
    let module = naga::front::wgsl::parse_str(&compose("contact_forces").unwrap()).unwrap();
    let value = |name: &str| -> u32 {
        let (_, c) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("const {name}"));
        match module.global_expressions[c.init] {
            naga::Expression::Literal(naga::Literal::U32(v)) => v,
            ref e => panic!("const {name} is {e:?}"),
        }
    };
    assert_eq!(value("WG"), WG);
    assert_eq!(value("MAX_MESHES"), MAX_MESHES);
    assert_eq!(value("ERR_TRI_BINS"), ERR_TRI_BINS);
    assert_eq!(value("ERR_WALL_TOUCH"), ERR_WALL_TOUCH);
    assert_eq!(value("WALL_SLOTS"), WALL_SLOTS);
    assert_eq!(value("MESH_SHARES"), MESH_SHARES);
    assert_eq!(value("CONTACT_SLOTS"), CONTACT_SLOTS);
    assert_eq!(value("IN_CONTACT"), IN_CONTACT);
    assert_eq!(value("SLOT_SHIFT"), SLOT_SHIFT);
    assert_eq!(value("SLOT_BITS"), SLOT_BITS);
    assert_eq!(value("INDEX_MASK"), INDEX_MASK);
    assert_eq!(value("ERR_NAN"), ERR_NAN);
    assert_eq!(value("ERR_ESCAPED"), ERR_ESCAPED);
    assert_eq!(value("ERR_RUNAWAY"), ERR_RUNAWAY);
}

#[test]
fn every_render_shader_validates_with_naga() {
    let mut failures = Vec::new();
    for (name, _) in RENDER {
        match validate_render(name) {
            Err(e) => failures.push(e.to_string()),
            Ok((module, _)) => {
                for (entry, stage) in [
                    ("vs_main", naga::ShaderStage::Vertex),
                    ("fs_main", naga::ShaderStage::Fragment),
                ] {
                    if !module
                        .entry_points
                        .iter()
                        .any(|e| e.name == entry && e.stage == stage)
                    {
                        failures.push(format!(
                            "render/{name}.wgsl has no {stage:?} entry point {entry}"
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_render_wgsl_file_is_registered() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/render");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        assert!(
            path.extension().is_some_and(|e| e == "wgsl"),
            "shaders/render/{} is not a .wgsl file",
            path.display()
        );
        assert!(
            RENDER.iter().any(|(n, _)| *n == stem),
            "render/{stem}.wgsl is not in gpu::shaders::RENDER"
        );
        seen += 1;
    }
    assert_eq!(
        seen,
        RENDER.len(),
        "RENDER lists a file that is not in shaders/render"
    );
    assert!(compose_render("no_such_shader").is_err());
}
