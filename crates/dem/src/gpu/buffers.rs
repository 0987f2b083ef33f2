//! Buffer creation and blocking readback.

use crate::error::EngineError;
use bytemuck::Pod;
use wgpu::util::DeviceExt;

/// Usage of every engine buffer: bindable, writable from the host, copyable out.
pub const STORAGE: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE
    .union(wgpu::BufferUsages::COPY_DST)
    .union(wgpu::BufferUsages::COPY_SRC);

/// A storage buffer holding `data` (at least one element: empty bindings are invalid).
pub fn storage_init<T: Pod + Default>(
    device: &wgpu::Device,
    label: &str,
    data: &[T],
    extra: wgpu::BufferUsages,
) -> wgpu::Buffer {
    let fallback = [T::default()];
    let contents: &[T] = if data.is_empty() { &fallback } else { data };
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(contents),
        usage: STORAGE | extra,
    })
}

/// A zeroed storage buffer of `bytes` (at least 16).
pub fn storage_zeroed(device: &wgpu::Device, label: &str, bytes: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16).next_multiple_of(16),
        usage: STORAGE,
        mapped_at_creation: false,
    })
}

pub fn uniform_init<T: Pod>(device: &wgpu::Device, label: &str, value: &T) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::bytes_of(value),
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
    })
}

/// Copy `count` elements of `src` (from element 0) to the host. Blocks.
pub fn read_back<T: Pod>(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    src: &wgpu::Buffer,
    count: usize,
) -> Result<Vec<T>, EngineError> {
    let bytes = (count * std::mem::size_of::<T>()) as u64;
    if bytes == 0 {
        return Ok(Vec::new());
    }
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("scoop.readback"),
        size: bytes.next_multiple_of(4),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("scoop.readback"),
    });
    encoder.copy_buffer_to_buffer(src, 0, &staging, 0, bytes.next_multiple_of(4));
    queue.submit([encoder.finish()]);
    map_read(device, &staging, bytes)
}

/// The first `bytes` of each of `sources` (in one submission and one wait:
/// each wait drains the adapter's queue, which costs a small scene more
/// than the copy), as 32-bit words, one vector a source.
pub fn read_back_words(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sources: &[(&wgpu::Buffer, u64)],
) -> Result<Vec<Vec<u32>>, EngineError> {
    let ranges: Vec<_> = sources
        .iter()
        .map(|&(src, bytes)| (src, 0..bytes))
        .collect();
    read_back_ranges(device, queue, &ranges)
}

/// The byte range of each of `sources` (offsets multiples of 4), in one
/// submission and one wait, as 32-bit words, one vector a source.
pub fn read_back_ranges(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    sources: &[(&wgpu::Buffer, std::ops::Range<u64>)],
) -> Result<Vec<Vec<u32>>, EngineError> {
    let total: u64 = sources
        .iter()
        .map(|(_, r)| (r.end - r.start).next_multiple_of(4))
        .sum();
    if total == 0 {
        return Ok(vec![Vec::new(); sources.len()]);
    }
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("scoop.readback"),
        size: total,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("scoop.readback"),
    });
    let mut at = 0;
    for (src, range) in sources {
        let b = (range.end - range.start).next_multiple_of(4);
        if b > 0 {
            encoder.copy_buffer_to_buffer(src, range.start, &staging, at, b);
        }
        at += b;
    }
    queue.submit([encoder.finish()]);
    let words: Vec<u32> = map_read(device, &staging, total)?;
    let mut out = Vec::with_capacity(sources.len());
    let mut at = 0usize;
    for (_, range) in sources {
        let w = (range.end - range.start).div_ceil(4) as usize;
        out.push(words[at..at + w].to_vec());
        at += w;
    }
    Ok(out)
}

/// Map an already-filled MAP_READ buffer and copy out its first `bytes`.
pub fn map_read<T: Pod>(
    device: &wgpu::Device,
    staging: &wgpu::Buffer,
    bytes: u64,
) -> Result<Vec<T>, EngineError> {
    map_read_after(device, staging, bytes, None)
}

/// [`map_read`] waiting only for `submission` (the one that wrote
/// `staging`) rather than for the last, so that later submissions keep the
/// adapter busy while the host reads.
pub fn map_read_after<T: Pod>(
    device: &wgpu::Device,
    staging: &wgpu::Buffer,
    bytes: u64,
    submission: Option<wgpu::SubmissionIndex>,
) -> Result<Vec<T>, EngineError> {
    let slice = staging.slice(..bytes.next_multiple_of(4));
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: submission,
            timeout: None,
        })
        .map_err(|e| EngineError::Gpu(e.to_string()))?;
    // The poll returns once the submission is done and its callbacks have
    // run, so the map has answered unless a later submission still uses
    // the buffer: a bug that waiting would turn into a hang (or, waiting for
    // that one too, into another batch's numbers).
    let mapped = match rx.try_recv() {
        Ok(r) => r,
        Err(std::sync::mpsc::TryRecvError::Empty) => {
            return Err(EngineError::Gpu(
                "a readback buffer was not ready when the submission that wrote it had finished: a later submission still uses it (a Scoop bug: please report it)"
                    .into(),
            ));
        }
        Err(e) => return Err(EngineError::Gpu(e.to_string())),
    };
    mapped.map_err(|e| EngineError::Gpu(format!("buffer map failed: {e}")))?;
    let out = {
        let view = slice
            .get_mapped_range()
            .map_err(|e| EngineError::Gpu(format!("{e:?}")))?;
        bytemuck::pod_collect_to_vec::<u8, T>(&view[..bytes as usize])
    };
    staging.unmap();
    Ok(out)
}
