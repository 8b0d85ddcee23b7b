//! Compositing partial images across ranks in visibility order: radix-k (Peterka et al.,
//! 2009), which is binary swap when every round has radix 2 and direct send when one round has
//! radix N. The ranks are numbered by their brick's place in the front-to-back order
//! (`position`); rounds go over the prime factors of the rank count, smallest first. In round
//! `r` of radix `k`, the ranks whose positions differ only in digit `r` (mixed radix, digit 0
//! least significant) form a group: each keeps one `k`-th of the group's current pixel range,
//! sends the other parts to their keepers and composites what it receives in digit order.
//! After round `r` a rank's pixels hold the contiguous run of positions that share its digits
//! above `r`, so the last round leaves each rank one finished piece of the image, and the
//! pieces together are the whole image.

use super::comm::Comm;
use super::partial::PartialImage;
use crate::error::{Error, Result};
use std::ops::Range;

/// Bytes and messages one rank sent and received.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Traffic {
    /// Bytes sent.
    pub bytes_sent: u64,
    /// Bytes received.
    pub bytes_received: u64,
    /// Messages sent.
    pub messages: u64,
}

impl std::ops::AddAssign for Traffic {
    fn add_assign(&mut self, other: Traffic) {
        self.bytes_sent += other.bytes_sent;
        self.bytes_received += other.bytes_received;
        self.messages += other.messages;
    }
}

/// The rounds' radices: the prime factors of `n`, smallest first (none for 1).
///
/// ```
/// use volray::render::sort_last::radices;
///
/// assert_eq!(radices(8), [2, 2, 2]); // binary swap
/// assert_eq!(radices(12), [2, 2, 3]);
/// assert_eq!(radices(7), [7]); // direct send
/// assert!(radices(1).is_empty());
/// ```
#[must_use]
pub fn radices(mut n: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut f = 2;
    while n > 1 {
        if f * f > n {
            out.push(n);
            break;
        }
        while n.is_multiple_of(f) {
            out.push(f);
            n /= f;
        }
        f += 1;
    }
    out
}

/// Part `m` of `k` of `range`, as equal as integers allow.
fn part(range: &Range<usize>, m: usize, k: usize) -> Range<usize> {
    let len = range.len();
    range.start + len * m / k..range.start + len * (m + 1) / k
}

/// The pixels the rank at `position` holds finished after every round, of an image of
/// `pixels` pixels split over `ranks` ranks.
#[must_use]
pub fn final_range(position: usize, ranks: usize, pixels: usize) -> Range<usize> {
    let mut range = 0..pixels;
    let mut stride = 1;
    for k in radices(ranks) {
        range = part(&range, (position / stride) % k, k);
        stride *= k;
    }
    range
}

/// Composites `image` (this rank's partial image, at `position` in the front-to-back order;
/// `rank_at[p]` is the rank at position `p`) with every other rank's. Returns the pixels this
/// rank now holds finished ([`final_range`]) and the traffic.
pub fn composite(
    comm: &dyn Comm,
    image: &mut PartialImage,
    position: usize,
    rank_at: &[usize],
) -> Result<(Range<usize>, Traffic)> {
    let n = comm.size();
    if rank_at.len() != n || position >= n || rank_at[position] != comm.rank() {
        return Err(Error::Invalid(format!(
            "rank {} at position {position} of an order of {} ranks that does not hold it",
            comm.rank(),
            rank_at.len()
        )));
    }
    let mut range = 0..image.len();
    let mut stride = 1;
    let mut traffic = Traffic::default();
    for k in radices(n) {
        let digit = (position / stride) % k;
        let member = |m: usize| rank_at[position - digit * stride + m * stride];
        let others: Vec<usize> = (0..k).filter(|&m| m != digit).collect();
        let payloads: Vec<(usize, Vec<u8>)> = others
            .iter()
            .map(|&m| (member(m), image.encode(part(&range, m, k))))
            .collect();
        let sends: Vec<(usize, &[u8])> = payloads.iter().map(|(r, b)| (*r, &b[..])).collect();
        let from: Vec<usize> = others.iter().map(|&m| member(m)).collect();
        let received = comm.exchange(&sends, &from)?;
        let mine = part(&range, digit, k);
        // Over is associative: the fronts are laid on nearest first, the backs under
        // nearest first, which is the digit order.
        let mut fronts: Vec<(usize, &Vec<u8>)> = Vec::new();
        let mut backs: Vec<(usize, &Vec<u8>)> = Vec::new();
        for (&m, bytes) in others.iter().zip(&received) {
            if m < digit {
                fronts.push((m, bytes));
            } else {
                backs.push((m, bytes));
            }
        }
        for &(m, bytes) in fronts.iter().rev() {
            image.composite_bytes(mine.clone(), bytes, true, member(m))?;
        }
        for &(m, bytes) in &backs {
            image.composite_bytes(mine.clone(), bytes, false, member(m))?;
        }
        traffic.bytes_sent += payloads.iter().map(|(_, b)| b.len() as u64).sum::<u64>();
        traffic.bytes_received += received.iter().map(|b| b.len() as u64).sum::<u64>();
        traffic.messages += payloads.len() as u64;
        range = mine;
        stride *= k;
    }
    Ok((range, traffic))
}

/// Gathers every rank's finished pixels ([`composite`]) to rank 0, which returns the whole
/// image; the other ranks return `None`.
pub fn gather(
    comm: &dyn Comm,
    image: PartialImage,
    position_of: &[usize],
) -> Result<(Option<PartialImage>, Traffic)> {
    let (n, pixels) = (comm.size(), image.len());
    let mine = final_range(position_of[comm.rank()], n, pixels);
    let mut traffic = Traffic::default();
    if comm.rank() != 0 {
        let bytes = image.encode(mine);
        comm.exchange(&[(0, &bytes)], &[])?;
        traffic.bytes_sent = bytes.len() as u64;
        traffic.messages = 1;
        return Ok((None, traffic));
    }
    let from: Vec<usize> = (1..n).collect();
    let received = comm.exchange(&[], &from)?;
    let mut whole = image;
    for (&r, bytes) in from.iter().zip(&received) {
        let range = final_range(position_of[r], n, pixels);
        // Laid over nothing: transmittance 1 and no colour there before.
        for i in range.clone() {
            whole.color[i] = crate::color::Rgb::ZERO;
            whole.transmittance[i] = 1.0;
        }
        whole.composite_bytes(range, bytes, true, r)?;
        traffic.bytes_received += bytes.len() as u64;
    }
    Ok((Some(whole), traffic))
}

/// The product of the transmittances of the ranks in front of this one, per pixel (an
/// exclusive scan over positions by recursive doubling, in `ceil(log2 n)` rounds): what lies
/// in front of this rank's brick along each pixel's ray.
pub fn front_transmittance(
    comm: &dyn Comm,
    transmittance: &[f32],
    position: usize,
    rank_at: &[usize],
) -> Result<(Vec<f32>, Traffic)> {
    let n = comm.size();
    let mut inclusive = transmittance.to_vec();
    let mut exclusive = vec![1.0f32; transmittance.len()];
    let mut traffic = Traffic::default();
    let mut d = 1;
    while d < n {
        let bytes: Vec<u8> = inclusive.iter().flat_map(|v| v.to_le_bytes()).collect();
        let sends: Vec<(usize, &[u8])> = (position + d < n)
            .then(|| (rank_at[position + d], &bytes[..]))
            .into_iter()
            .collect();
        let from: Vec<usize> = (position >= d)
            .then(|| rank_at[position - d])
            .into_iter()
            .collect();
        let received = comm.exchange(&sends, &from)?;
        if let (Some(bytes_in), Some(&r)) = (received.first(), from.first()) {
            if bytes_in.len() != 4 * inclusive.len() {
                return Err(Error::Invalid(format!(
                    "rank {r} sent {} bytes of transmittance for {} pixels",
                    bytes_in.len(),
                    inclusive.len()
                )));
            }
            for (i, b) in bytes_in.chunks_exact(4).enumerate() {
                let t = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                inclusive[i] *= t;
                exclusive[i] *= t;
            }
            traffic.bytes_received += bytes_in.len() as u64;
        }
        traffic.bytes_sent += sends.iter().map(|(_, b)| b.len() as u64).sum::<u64>();
        traffic.messages += sends.len() as u64;
        d *= 2;
    }
    Ok((exclusive, traffic))
}

#[cfg(test)]
mod tests {
    use super::super::comm::LocalComm;
    use super::super::partial::over;
    use super::*;
    use crate::color::Rgb;
    use crate::math::Rng;

    /// A partial image of `pixels` random colours and transmittances, some exactly 0 or 1.
    fn random_partial(pixels: usize, seed: u64) -> PartialImage {
        let mut rng = Rng::for_sample(seed, 0, 0);
        let mut p = PartialImage::empty(pixels);
        for i in 0..pixels {
            let t = match i % 7 {
                0 => 0.0,
                1 => 1.0,
                _ => rng.uniform(),
            };
            p.transmittance[i] = t;
            p.color[i] = Rgb::new(rng.uniform(), rng.uniform(), rng.uniform()) * (1.0 - t);
        }
        p
    }

    #[test]
    fn final_ranges_tile_the_image() {
        for ranks in 1..=13 {
            for pixels in [0, 1, 5, 97, 1000] {
                let mut covered = vec![0u8; pixels];
                for p in 0..ranks {
                    for i in final_range(p, ranks, pixels) {
                        covered[i] += 1;
                    }
                }
                assert!(
                    covered.iter().all(|&c| c == 1),
                    "{ranks} ranks, {pixels} px"
                );
            }
        }
    }

    #[test]
    fn radix_k_equals_compositing_in_order_for_any_rank_count() {
        let pixels = 101;
        for ranks in [1, 2, 3, 4, 5, 6, 7, 8, 9, 12] {
            // A shuffled visibility order: position p holds rank rank_at[p].
            let mut rank_at: Vec<usize> = (0..ranks).collect();
            rank_at.sort_by_key(|&r| (r * 2_654_435_761) % 1009);
            let mut position_of = vec![0; ranks];
            for (p, &r) in rank_at.iter().enumerate() {
                position_of[r] = p;
            }
            let images: Vec<PartialImage> = (0..ranks)
                .map(|r| random_partial(pixels, r as u64))
                .collect();
            let mut expected = PartialImage::empty(pixels);
            for &r in &rank_at {
                for i in 0..pixels {
                    let back = (images[r].color[i], images[r].transmittance[i]);
                    let front = (expected.color[i], expected.transmittance[i]);
                    (expected.color[i], expected.transmittance[i]) = over(front, back);
                }
            }
            let got = std::thread::scope(|s| {
                let handles: Vec<_> = LocalComm::group(ranks)
                    .into_iter()
                    .map(|comm| {
                        let (mut image, rank_at, position_of) =
                            (images[comm.rank()].clone(), &rank_at, &position_of);
                        s.spawn(move || {
                            let p = position_of[comm.rank()];
                            let (range, _) = composite(&comm, &mut image, p, rank_at).unwrap();
                            assert_eq!(range, final_range(p, ranks, pixels));
                            gather(&comm, image, position_of).unwrap().0
                        })
                    })
                    .collect();
                handles.into_iter().find_map(|h| h.join().unwrap()).unwrap()
            });
            for i in 0..pixels {
                let d = (got.color[i] - expected.color[i]).abs().max_element();
                let dt = (got.transmittance[i] - expected.transmittance[i]).abs();
                assert!(d < 1e-6 && dt < 1e-6, "{ranks} ranks, pixel {i}: {d} {dt}");
            }
        }
    }

    #[test]
    fn front_transmittance_is_the_product_of_the_positions_in_front() {
        let pixels = 9;
        for ranks in 1..=9 {
            let rank_at: Vec<usize> = (0..ranks).rev().collect();
            let t = |r: usize, i: usize| 0.5 + 0.05 * ((r * 7 + i) % 9) as f32;
            let got: Vec<(usize, Vec<f32>)> = std::thread::scope(|s| {
                let handles: Vec<_> = LocalComm::group(ranks)
                    .into_iter()
                    .map(|comm| {
                        let rank_at = &rank_at;
                        s.spawn(move || {
                            let r = comm.rank();
                            let mine: Vec<f32> = (0..pixels).map(|i| t(r, i)).collect();
                            let p = rank_at.iter().position(|&x| x == r).unwrap();
                            (p, front_transmittance(&comm, &mine, p, rank_at).unwrap().0)
                        })
                    })
                    .collect();
                handles.into_iter().map(|h| h.join().unwrap()).collect()
            });
            for (p, front) in got {
                for (i, &f) in front.iter().enumerate() {
                    let expected: f32 = rank_at[..p].iter().map(|&r| t(r, i)).product();
                    assert!((f - expected).abs() < 1e-6, "{ranks} ranks, position {p}");
                }
            }
        }
    }
}
