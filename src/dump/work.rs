//! How the frames get rendered and written: the animation's frames, on the CPU model or on the
//! Vulkan device with slots in flight, encoder threads behind a bounded queue, and the sink that
//! journals each frame once its file is in place (syncing every CHECKPOINT frames).

use super::*;

/// Encoder threads behind a bounded queue (none when not pipelined: frames are then encoded
/// inline). Returns the queue's sender, the receiver of finished rows, and the threads.
#[allow(clippy::type_complexity)]
pub(super) fn spawn_encoders(
    opts: &DumpOptions,
    out: &Path,
    n: u64,
) -> (
    Option<SyncSender<(Job, String)>>,
    Receiver<Result<Row>>,
    Vec<std::thread::JoinHandle<()>>,
) {
    let encoders = if opts.pipelined {
        std::thread::available_parallelism()
            .map_or(2, |n| n.get())
            .clamp(1, 4)
    } else {
        0
    };
    let (job_tx, job_rx) = sync_channel::<(Job, String)>(encoders * 2);
    let job_rx = Arc::new(std::sync::Mutex::new(job_rx));
    let (row_tx, row_rx) = std::sync::mpsc::channel::<Result<Row>>();
    let format = opts.format;
    let handles = (0..encoders)
        .map(|_| {
            let (rx, tx, out) = (job_rx.clone(), row_tx.clone(), out.to_path_buf());
            std::thread::spawn(move || {
                loop {
                    let next = rx.lock().unwrap_or_else(|p| p.into_inner()).recv();
                    let Ok((job, values)) = next else { break };
                    if tx
                        .send(write_frame(&out, n, format, &job, &values))
                        .is_err()
                    {
                        break;
                    }
                }
            })
        })
        .collect();
    (opts.pipelined.then_some(job_tx), row_rx, handles)
}

/// The animated scene's frames.
pub(super) struct Frames<'a> {
    pub(super) scene: &'a Scene,
    pub(super) anim: &'a Animation,
    pub(super) base: &'a Prepared,
    pub(super) n: u64,
}

impl Frames<'_> {
    pub(super) fn at(&self, i: u64) -> Result<Prepared> {
        let t = self.anim.frame_t(i, self.n);
        self.base
            .with_scene(&animate::apply(self.scene, self.anim, t))
    }

    /// The animated values of frame i, for its journal row.
    pub(super) fn values(&self, i: u64) -> String {
        Manifest::values(self.anim, self.anim.frame_t(i, self.n))
    }
}

/// Counters summed over the frames rendered.
#[derive(Default)]
pub(super) struct Totals {
    pub(super) gpu: Option<crate::gpu::PipelineStats>,
    pub(super) cpu: Option<crate::cpu::Stats>,
}

/// The frames to render, and how.
pub(super) struct Work<'a> {
    pub(super) frames: &'a Frames<'a>,
    pub(super) todo: &'a [u64],
    pub(super) opts: &'a DumpOptions,
}

impl Work<'_> {
    /// The frames on the CPU model, one after another.
    pub(super) fn on_cpu(&self, sink: &mut Sink, totals: &mut Totals) -> Result<()> {
        let (frames, opts) = (self.frames, self.opts);
        for &i in self.todo {
            let frame = frames.at(i)?;
            let (image, hdr, depth, stats) = if opts.format == Format::Exr {
                let (hdr, depth, st) = crate::cpu::render_hdr(&frame);
                let pixels = hdr.iter().map(|&x| crate::pixels::unorm8(x)).collect();
                let image = Rgba8 {
                    width: frame.scene.image.width,
                    height: frame.scene.image.height,
                    pixels,
                };
                (image, Some(hdr), depth, st)
            } else {
                let (image, depth, st) = crate::cpu::render_with_stats(&frame);
                (image, None, depth, st)
            };
            totals.cpu.get_or_insert_with(Default::default).add(&stats);
            let job = Job {
                index: i,
                image,
                hdr,
                depth: opts.depth.then_some(depth),
            };
            sink.push(job, frames.values(i))?;
        }
        Ok(())
    }

    /// The frames on the Vulkan device, with up to three in flight (one when not pipelined): a
    /// slot's frame is collected just before the slot is submitted again.
    pub(super) fn on_gpu(
        &self,
        session: &mut backend::Session,
        sink: &mut Sink,
        totals: &mut Totals,
    ) -> Result<()> {
        let (frames, opts) = (self.frames, self.opts);
        let slots = if opts.pipelined { 3 } else { 1 };
        let desc = RenderDesc {
            slots,
            depth: opts.depth,
            hdr: opts.format == Format::Exr,
            ..RenderDesc::single(frames.scene)
        };
        session.renderer(frames.base, &desc)?;
        let mut in_flight: std::collections::VecDeque<(usize, u64)> = Default::default();
        for (k, &i) in self.todo.iter().enumerate() {
            let slot = k % slots;
            // The captured frame alone between the capture's start and end: the frames before
            // it finished first, the ones after it submitted after.
            let capture = opts.capture_frame == Some(i);
            let r = session.current_renderer().expect("made above");
            if in_flight.len() == slots || capture {
                while let Some((s, j)) = in_flight.pop_front() {
                    collect_into(r, s, j, sink, &mut totals.gpu, frames.values(j))?;
                    if !capture {
                        break;
                    }
                }
            }
            if capture && !session.capture_start() {
                return Err(Error::runtime(
                    "internal: --capture-frame without a capture",
                ));
            }
            let r = session.current_renderer().expect("made above");
            r.submit(slot, &frames.at(i)?)?;
            if capture {
                collect_into(r, slot, i, sink, &mut totals.gpu, frames.values(i))?;
                session.capture_finish()?;
            } else {
                in_flight.push_back((slot, i));
            }
        }
        let r = session.current_renderer().expect("made above");
        while let Some((s, j)) = in_flight.pop_front() {
            collect_into(r, s, j, sink, &mut totals.gpu, frames.values(j))?;
        }
        Ok(())
    }
}

/// Wait for the frame in `slot` (frame index `index`) and hand it to the encoders.
pub(super) fn collect_into(
    r: &mut Renderer,
    slot: usize,
    index: u64,
    sink: &mut Sink,
    total: &mut Option<crate::gpu::PipelineStats>,
    values: String,
) -> Result<()> {
    let o = r.collect(slot)?;
    add_gpu(total, o.stats);
    sink.push(
        Job {
            index,
            image: o.image,
            hdr: o.hdr,
            depth: o.depth,
        },
        values,
    )
}

pub(super) fn add_gpu(
    total: &mut Option<crate::gpu::PipelineStats>,
    s: Option<crate::gpu::PipelineStats>,
) {
    if let Some(s) = s {
        let t = total.get_or_insert_with(Default::default);
        t.vertex_invocations += s.vertex_invocations;
        t.clipping_invocations += s.clipping_invocations;
        t.clipping_primitives += s.clipping_primitives;
        t.fragment_invocations += s.fragment_invocations;
    }
}

/// Where finished frames go: the encoder queue (or inline encoding), then the journal.
pub(super) struct Sink<'a> {
    pub(super) tx: Option<SyncSender<(Job, String)>>,
    pub(super) rows: Receiver<Result<Row>>,
    pub(super) journal: &'a mut std::fs::File,
    pub(super) done: &'a mut BTreeMap<u64, String>,
    pub(super) bar: &'a mut Bar,
    pub(super) out: &'a Path,
    pub(super) frames: u64,
    pub(super) format: Format,
    /// Rows appended since the journal was last synced.
    pub(super) unsynced: u32,
    /// The video being written as the frames render, in order.
    pub(super) video: Option<&'a mut video::Feed>,
}

/// Frames between syncs of the journal (see `Sink::checkpoint`).
pub(super) const CHECKPOINT: u32 = 32;

impl Sink<'_> {
    pub(super) fn push(&mut self, job: Job, values: String) -> Result<()> {
        if let Some(v) = self.video.as_mut() {
            v.send(job.image.pixels.clone())?;
        }
        match &self.tx {
            Some(tx) => {
                tx.send((job, values))
                    .map_err(|_| Error::runtime("an encoder thread stopped"))?;
                while let Ok(row) = self.rows.try_recv() {
                    self.record(row?)?;
                }
                Ok(())
            }
            None => {
                let row = write_frame(self.out, self.frames, self.format, &job, &values)?;
                self.record(row)
            }
        }
    }

    pub(super) fn record(&mut self, row: Row) -> Result<()> {
        writeln!(self.journal, "{}", row.line)
            .map_err(|e| Error::runtime(format!("cannot append to frames.csv: {e}")))?;
        self.done.insert(row.index, row.line);
        self.bar.tick();
        self.unsynced += 1;
        if self.unsynced >= CHECKPOINT {
            self.checkpoint()?;
        }
        Ok(())
    }

    /// Make the journal and the renames so far durable: one sync per CHECKPOINT frames rather
    /// than one per file (about 5 ms a frame here). Frames are written without a sync
    /// (`write_complete`); a power cut can lose a journaled file's data, which `--resume`
    /// sees by its hash and renders again.
    pub(super) fn checkpoint(&mut self) -> Result<()> {
        self.unsynced = 0;
        self.journal
            .sync_data()
            .and_then(|()| std::fs::File::open(self.out)?.sync_all())
            .map_err(|e| Error::runtime(format!("cannot sync {}: {e}", self.out.display())))
    }

    /// Close the queue and record what the encoders still finish.
    pub(super) fn finish(&mut self) -> Result<()> {
        drop(self.tx.take());
        let mut first_error = None;
        while let Ok(row) = self.rows.recv() {
            match row {
                Ok(r) => self.record(r)?,
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// The dump's progress: frames, rate and ETA on a terminal; nothing otherwise (the summary line
/// says it at the end).
pub(super) struct Bar(crate::progress::Bar);

impl Bar {
    pub(super) fn new(total: u64, mode: Progress) -> Bar {
        Bar(crate::progress::Bar::new(
            total,
            "dump",
            "frames",
            mode == Progress::Auto,
            false,
        ))
    }

    pub(super) fn tick(&mut self) {
        self.0.inc("");
    }

    pub(super) fn finish(&mut self) {
        self.0.finish();
    }
}
