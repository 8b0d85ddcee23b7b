//! How the processes of a sort-last render talk: a [`Comm`] sends byte messages between
//! ranks. MPI implements it in the `volray` binary (feature `mpi`); [`LocalComm`] runs the
//! same algorithms between threads of one process, for tests and for simulating a cluster.

use crate::error::{Error, Result};
use std::sync::Mutex;
use std::sync::mpsc::{Receiver, Sender, channel};

/// A group of `size` ranks exchanging byte messages. Between two ranks, messages arrive in the
/// order they were sent (MPI's non-overtaking rule).
pub trait Comm {
    /// This process's rank, `0 .. size`.
    fn rank(&self) -> usize;

    /// The number of ranks.
    fn size(&self) -> usize;

    /// Sends each `(to, bytes)` without waiting for it to be received, then receives one
    /// message from each rank of `from`, in that order. Sends never wait for the peer's
    /// receive, so ranks may exchange with each other in the same call without deadlock.
    fn exchange(&self, sends: &[(usize, &[u8])], from: &[usize]) -> Result<Vec<Vec<u8>>>;
}

/// A rank of a group of threads in one process: unbounded channels, one per ordered pair.
#[derive(Debug)]
pub struct LocalComm {
    rank: usize,
    /// `to[r]` sends to rank `r`.
    to: Vec<Sender<Vec<u8>>>,
    /// `from[r]` receives what rank `r` sent to this one.
    from: Vec<Mutex<Receiver<Vec<u8>>>>,
}

impl LocalComm {
    /// The `n` ranks of a new group, to be moved into `n` threads.
    ///
    /// ```
    /// use volray::render::sort_last::{Comm, LocalComm};
    ///
    /// let [a, b]: [LocalComm; 2] = LocalComm::group(2).try_into().unwrap();
    /// let other = std::thread::spawn(move || b.exchange(&[(0, b"from 1")], &[0]).unwrap());
    /// let got = a.exchange(&[(1, b"from 0")], &[1])?;
    /// assert_eq!(got, vec![b"from 1".to_vec()]);
    /// assert_eq!(other.join().unwrap(), vec![b"from 0".to_vec()]);
    /// # Ok::<(), volray::Error>(())
    /// ```
    #[must_use]
    pub fn group(n: usize) -> Vec<LocalComm> {
        // channels[from][to]
        let mut senders: Vec<Vec<Sender<Vec<u8>>>> = Vec::with_capacity(n);
        let mut receivers: Vec<Vec<Option<Receiver<Vec<u8>>>>> =
            (0..n).map(|_| (0..n).map(|_| None).collect()).collect();
        for from in 0..n {
            let mut row = Vec::with_capacity(n);
            for inbox in receivers.iter_mut() {
                let (tx, rx) = channel();
                row.push(tx);
                inbox[from] = Some(rx);
            }
            senders.push(row);
        }
        senders
            .into_iter()
            .zip(receivers)
            .enumerate()
            .map(|(rank, (to, from))| LocalComm {
                rank,
                to,
                from: from
                    .into_iter()
                    .map(|r| Mutex::new(r.expect("every pair has a channel")))
                    .collect(),
            })
            .collect()
    }
}

impl Comm for LocalComm {
    fn rank(&self) -> usize {
        self.rank
    }

    fn size(&self) -> usize {
        self.to.len()
    }

    fn exchange(&self, sends: &[(usize, &[u8])], from: &[usize]) -> Result<Vec<Vec<u8>>> {
        let gone = |r: usize| Error::Invalid(format!("rank {r} of the local group has stopped"));
        for &(to, bytes) in sends {
            let tx = self.to.get(to).ok_or_else(|| gone(to))?;
            tx.send(bytes.to_vec()).map_err(|_| gone(to))?;
        }
        from.iter()
            .map(|&r| {
                let rx = self.from.get(r).ok_or_else(|| gone(r))?;
                let rx = rx.lock().map_err(|_| gone(r))?;
                rx.recv().map_err(|_| gone(r))
            })
            .collect()
    }
}

/// Runs `rank` on a [`LocalComm`] group of threads, one per input (each moved into its
/// thread), and collects rank 0's image and every rank's report in rank order: the way the
/// in-process renders (sort-last and image-parallel) run their ranks.
pub(crate) fn on_local_ranks<T, F>(
    inputs: Vec<T>,
    rank: F,
) -> Result<(crate::image::Image, Vec<super::RankReport>)>
where
    T: Send,
    F: Fn(&LocalComm, T) -> Result<(Option<crate::image::Image>, super::RankReport)> + Sync,
{
    let ranks = inputs.len();
    let rank = &rank;
    let results: Vec<Result<_>> = std::thread::scope(|scope| {
        let handles: Vec<_> = LocalComm::group(ranks)
            .into_iter()
            .zip(inputs)
            .map(|(comm, input)| scope.spawn(move || rank(&comm, input)))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(Error::Invalid("a rank's thread panicked".into())))
            })
            .collect()
    });
    let mut image = None;
    let mut reports = Vec::with_capacity(ranks);
    for r in results {
        let (img, report) = r?;
        image = image.or(img);
        reports.push(report);
    }
    let image = image.ok_or_else(|| Error::Invalid("rank 0 returned no image".into()))?;
    Ok((image, reports))
}

/// `options` for each of `ranks` ranks run as threads of this process: the render threads
/// (0: every logical CPU) shared among them, at least one each.
pub(crate) fn options_per_rank(
    options: crate::render::RenderOptions,
    ranks: usize,
) -> crate::render::RenderOptions {
    let threads = match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    };
    crate::render::RenderOptions {
        threads: threads.div_ceil(ranks.max(1)).max(1),
        ..options
    }
}
