//! The engine's benchmark, its LIGGGHTS export, and the adapters.

use super::*;

pub(crate) fn bed_height(layers: Option<u32>) -> BedHeight {
    layers.map_or(BedHeight::HalfWidth, BedHeight::Layers)
}

pub(crate) fn bench(
    particles: &[u32],
    case: &BenchCase,
    adapter: Option<AdapterChoice>,
    out: Option<&Path>,
) -> Result<()> {
    // the adapter first: one that cannot be had leaves no folder behind
    let ctx = GpuContext::new(choose_adapter(adapter)?)?;
    if let Some(parent) = out.and_then(Path::parent)
        && !parent.as_os_str().is_empty()
    {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("cannot create the folder '{}'", parent.display()))?;
    }
    let mut results = Vec::new();
    for &n in particles {
        let r = run_bench(&ctx, n, case).with_context(|| format!("benchmark of {n} particles"))?;
        let lines = [Some(r.to_string()), r.profile_line()];
        results.push(r);
        // The file first: a reader that closes stdout early (`| head -1`)
        // must not cost the case its record.
        if let Some(path) = out {
            let doc = scoop::bench::BenchFile {
                scoop_version: env!("CARGO_PKG_VERSION"),
                adapter: ctx.describe(),
                results: &results,
            };
            scoop::output::write_record_atomic(path, &doc)?;
        }
        for line in lines.into_iter().flatten() {
            println!("{line}");
        }
    }
    Ok(())
}

pub(crate) fn bench_export(particles: u32, height: BedHeight, out: &Path) -> Result<()> {
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the folder '{}'", out.display()))?;
    let setup = scoop::bench::bed_setup_with(particles, 1, height);
    let (data, params) = scoop::bench::liggghts_files(&setup);
    write_atomic(&out.join("bed.data"), data.as_bytes())?;
    write_atomic(&out.join("params.in"), params.as_bytes())?;
    log::info!(
        "wrote the {particles}-sphere bed (dt {:.4e} s, skin {:.3e} m) to {}/bed.data and params.in",
        setup.dt,
        setup.skin,
        out.display()
    );
    Ok(())
}

// ---------------------------------------------------------------- adapters

pub(crate) fn adapters() -> Result<()> {
    let instance = scoop::gpu::context::instance(wgpu::InstanceFlags::default())?;
    let found = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    if found.is_empty() {
        return Err(scoop::gpu::context::no_adapter_error("usable", &found).into());
    }
    for a in &found {
        let i = a.get_info();
        println!(
            "{} ({:?}, {:?}), driver {} {}",
            i.name, i.backend, i.device_type, i.driver, i.driver_info
        );
    }
    let choice = choose_adapter(None)?;
    let ctx = GpuContext::new(choice)?;
    println!("chosen ({choice:?}): {}", ctx.describe());
    Ok(())
}
