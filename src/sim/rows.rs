//! The rows compiled RK4 steps record themselves ([`Model::rk4_steps`]): room in a run's log,
//! probes and histories, opened before a call of the steps and taken in after it.

use super::Recorder;
use crate::accel::runtime::Sink;
use crate::blocks::History;
use crate::model::Model;

/// The free rows of a run's recorders that compiled steps write, and the signals each reads:
/// made once per run (so that opening allocates nothing), opened before each call. The steps
/// write the times into the log's; the others get them copied.
#[derive(Debug)]
pub(super) struct OpenRows {
    /// Each history port's signals (indices into the signal buffer), in order.
    port_indices: Vec<Vec<usize>>,
    /// The first free time of the log, when room is open.
    open_times: Option<*mut f64>,
    /// Where a step whose row the run records itself writes its time.
    spare_time: f64,
    /// The first free row of each recorder that has columns: the log, the probes, each
    /// history's ports.
    pub sinks: Vec<Sink>,
}

impl OpenRows {
    /// Nothing open yet, for a run of `model` with `histories`.
    pub fn new(model: &Model, histories: &[(usize, History)]) -> Self {
        let port_indices: Vec<Vec<usize>> = histories
            .iter()
            .flat_map(|(b, _)| model.input_slots(*b).iter().map(|s| s.range().collect()))
            .collect();
        Self {
            open_times: None,
            spare_time: 0.0,
            sinks: Vec::with_capacity(2 + port_indices.len()),
            port_indices,
        }
    }

    /// Where the steps write their times: the log's room when it is open, else room for one.
    pub fn times(&mut self) -> *mut f64 {
        self.open_times.unwrap_or(&raw mut self.spare_time)
    }

    /// Opens room for `rows` rows in every recorder: whether they all have it (else none is
    /// open).
    pub fn open(
        &mut self,
        rows: usize,
        log: &mut Recorder,
        probes: &mut Recorder,
        histories: &mut [(usize, History)],
    ) -> bool {
        let opened = self.try_open(rows, log, probes, histories).is_some();
        if !opened {
            self.close();
        }
        opened
    }

    fn try_open(
        &mut self,
        rows: usize,
        log: &mut Recorder,
        probes: &mut Recorder,
        histories: &mut [(usize, History)],
    ) -> Option<()> {
        self.sinks.clear();
        self.open_times = Some(room(&mut log.t, rows)?);
        room(&mut probes.t, rows)?;
        for recorder in [log, probes] {
            open_sink(&mut self.sinks, &mut recorder.data, &recorder.indices, rows)?;
        }
        let mut ports = self.port_indices.iter();
        for (_, history) in histories {
            room(&mut history.t, rows)?;
            for (_, data) in &mut history.ports {
                open_sink(&mut self.sinks, data, ports.next()?, rows)?;
            }
        }
        Some(())
    }

    /// Takes the first `rows` rows of the open room into the recorders (the log's times into
    /// the others'), and closes it.
    ///
    /// # Safety
    /// Room was opened in these recorders for at least `rows` rows, nothing touched them
    /// since, and the compiled steps wrote those rows.
    pub unsafe fn commit(
        &mut self,
        rows: usize,
        log: &mut Recorder,
        probes: &mut Recorder,
        histories: &mut [(usize, History)],
    ) {
        // SAFETY: the rows lie in the room opened, and they were written (the caller's
        // promise).
        unsafe {
            grow(&mut log.t, rows);
            for recorder in [&mut *log, &mut *probes] {
                grow(&mut recorder.data, rows * recorder.indices.len());
            }
            for (_, history) in &mut *histories {
                for (width, data) in &mut history.ports {
                    grow(data, rows * *width);
                }
            }
        }
        // the room opened holds them: no allocation
        let times = &log.t[log.t.len() - rows..];
        probes.t.extend_from_slice(times);
        for (_, history) in histories {
            history.t.extend_from_slice(times);
        }
        self.close();
    }

    /// Closes the room: a step writes its time into the spare one.
    fn close(&mut self) {
        self.sinks.clear();
        self.open_times = None;
    }
}

/// Opens room for `rows` rows of `data`, a recorder's buffer of the signals `indices`: a sink
/// into `sinks` when it has columns. `None` when it has not the room.
fn open_sink(
    sinks: &mut Vec<Sink>,
    data: &mut Vec<f64>,
    indices: &[usize],
    rows: usize,
) -> Option<()> {
    let columns = indices.len();
    let data = room(data, rows.checked_mul(columns)?)?;
    if columns > 0 {
        sinks.push(Sink {
            data,
            indices: indices.as_ptr(),
            columns: columns as u64,
        });
    }
    Some(())
}

/// The first free value of `data` when it has room for `values` more.
fn room(data: &mut Vec<f64>, values: usize) -> Option<*mut f64> {
    (data.capacity() - data.len() >= values).then(|| data.spare_capacity_mut().as_mut_ptr().cast())
}

/// Takes the next `values` values of `data`'s room in.
///
/// # Safety
/// They lie in its capacity and were written.
unsafe fn grow(data: &mut Vec<f64>, values: usize) {
    // SAFETY: as the caller promises.
    unsafe { data.set_len(data.len() + values) }
}
