//! Droplets of a dispersed phase in an open scene (a droplet generator): each one from the output
//! at which it pinches off its thread to the output at which it reaches an outlet, with its
//! volume and length; the count that left and the generation period.
//!
//! At each output the dispersed phase's particles, fluid and buffer alike, are split into connected
//! regions (neighbours closer than 1.5 spacings). A region holding an inlet's buffer particles is
//! the thread still fed by its inlet; one holding none is a droplet; one holding an outlet's, or
//! next to its buffer, is a droplet leaving. A droplet keeps its number from output to output through its particles'
//! persistent ids (the number most of its particles carried at the previous output), so a region
//! that carried none is a droplet that pinched off since.

use super::measure::Regions;
use super::Simulation;
use crate::lower::particles::Kind;
use crate::math::Vector;
use serde::{Deserialize, Serialize};

/// One droplet's history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Droplet {
    /// Its number, in the order of pinch-off (from 0).
    pub number: usize,
    /// The first output at which it was free of its thread, s.
    pub pinched_at: f64,
    /// Its volume then, m³ (in 2D, its area times the scene's thickness).
    pub volume_at_pinch_off: f64,
    /// Its length along the outlet's axis then (the extent of its particles plus a spacing), m.
    pub length_at_pinch_off: f64,
    /// The last output at which it was whole (free of every buffer), s.
    pub whole_at: f64,
    /// Its volume then, m³.
    pub volume: f64,
    /// Its length then, m.
    pub length: f64,
    /// The first output at which it touched an outlet's buffer, s.
    // Written even when absent: the checkpoint's format has no optional fields.
    #[serde(default)]
    pub left_at: Option<f64>,
    /// A satellite: at pinch-off under a tenth of the volume of the last droplet that was not one
    /// (a fragment of the thread's neck). Satellites are listed but kept out of the count that
    /// left, the period, the cycle's means and the volume change.
    pub satellite: bool,
}

impl Droplet {
    /// `V_whole / V_pinch-off - 1` over its way downstream.
    pub fn volume_change(&self) -> f64 {
        self.volume / self.volume_at_pinch_off - 1.0
    }
}

/// The droplets of a run so far, and what ties the next output's regions to them.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Droplets {
    /// The dispersed phase.
    pub phase: usize,
    /// The axis lengths are measured along (the first outlet's).
    pub axis: usize,
    /// Every droplet seen, in order of pinch-off.
    pub list: Vec<Droplet>,
    /// At the previous output: each droplet particle's id and droplet number, sorted by id.
    last: Vec<(u32, usize)>,
}

/// A satellite's largest volume, as a fraction of the last droplet's ([`Droplet::satellite`]).
const SATELLITE: f64 = 0.1;

/// A connected region of the dispersed phase at one output.
struct Region {
    /// Its fluid particles' ids.
    ids: Vec<u32>,
    /// Touches an inlet's buffer.
    fed: bool,
    /// Touches an outlet's buffer.
    leaving: bool,
    volume: f64,
    length: f64,
}

impl Droplets {
    /// Droplets of `phase`, measured along `axis`.
    pub fn new(phase: usize, axis: usize) -> Self {
        Droplets { phase, axis, list: Vec::new(), last: Vec::new() }
    }

    /// Takes the regions at the simulation's present time.
    pub fn observe<V: Vector>(&mut self, sim: &Simulation<V>) {
        let regions = regions(sim, self.phase, self.axis);
        self.advance(sim.time, regions);
    }

    /// Ties the regions at time `t` to the droplets of the previous output.
    fn advance(&mut self, t: f64, regions: Vec<Region>) {
        let mut now: Vec<(u32, usize)> = Vec::new();
        let mut regions: Vec<Region> = regions.into_iter().filter(|r| !r.fed && !r.ids.is_empty()).collect();
        // The largest first: where a droplet split, its larger part keeps its number.
        regions.sort_by_key(|r| std::cmp::Reverse(r.ids.len()));
        for r in regions {
            // The droplet most of its particles belonged to at the last output (ties: the lower
            // number).
            let mut votes: Vec<usize> = r
                .ids
                .iter()
                .filter_map(|id| self.last.binary_search_by_key(id, |e| e.0).ok().map(|k| self.last[k].1))
                .collect();
            votes.sort_unstable();
            let mut best: Option<(usize, usize)> = None;
            let mut k = 0;
            while k < votes.len() {
                let run = votes[k..].iter().take_while(|&&v| v == votes[k]).count();
                if best.is_none_or(|(_, most)| run > most) {
                    best = Some((votes[k], run));
                }
                k += run;
            }
            let claimed = best.map(|(d, _)| d).filter(|&d| !now.iter().any(|e| e.1 == d));
            let number = match claimed {
                Some(d) => d,
                None => {
                    let d = self.list.len();
                    let satellite = self
                        .list
                        .iter()
                        .rev()
                        .find(|d| !d.satellite)
                        .is_some_and(|p| r.volume < SATELLITE * p.volume_at_pinch_off);
                    self.list.push(Droplet {
                        number: d,
                        pinched_at: t,
                        volume_at_pinch_off: r.volume,
                        length_at_pinch_off: r.length,
                        whole_at: t,
                        volume: r.volume,
                        length: r.length,
                        left_at: None,
                        satellite,
                    });
                    d
                }
            };
            let d = &mut self.list[number];
            if r.leaving {
                d.left_at.get_or_insert(t);
            } else if d.left_at.is_none() {
                d.whole_at = t;
                d.volume = r.volume;
                d.length = r.length;
            }
            now.extend(r.ids.iter().map(|&id| (id, number)));
        }
        now.sort_unstable();
        self.last = now;
    }

    /// The droplets, satellites aside.
    fn primary(&self) -> impl Iterator<Item = &Droplet> {
        self.list.iter().filter(|d| !d.satellite)
    }

    /// The droplets that reached an outlet (satellites aside).
    pub fn left(&self) -> impl Iterator<Item = &Droplet> {
        self.primary().filter(|d| d.left_at.is_some())
    }

    /// The mean time between successive pinch-offs and its standard deviation, s (from two
    /// intervals on: the first droplet follows the start-up, not the cycle; satellites aside).
    pub fn period(&self) -> Option<(f64, f64)> {
        let primary: Vec<&Droplet> = self.primary().collect();
        let gaps: Vec<f64> = primary.windows(2).skip(1).map(|w| w[1].pinched_at - w[0].pinched_at).collect();
        if gaps.is_empty() {
            return None;
        }
        let n = gaps.len() as f64;
        let mean = gaps.iter().sum::<f64>() / n;
        let var = gaps.iter().map(|g| (g - mean) * (g - mean)).sum::<f64>() / n;
        Some((mean, var.sqrt()))
    }

    /// The summary the report carries.
    pub fn summary(&self, phase: &str) -> DropletSummary {
        let left: Vec<&Droplet> = self.left().collect();
        let mean = |f: fn(&Droplet) -> f64, of: &[&Droplet]| {
            (!of.is_empty()).then(|| of.iter().map(|d| f(d)).sum::<f64>() / of.len() as f64)
        };
        // The lengths and volumes of the cycle: every droplet but the first (the start-up's).
        let cycle: Vec<&Droplet> = self.primary().skip(1).collect();
        DropletSummary {
            phase: phase.to_string(),
            pinched_off: self.primary().count(),
            satellites: self.list.len() - self.primary().count(),
            left: left.len(),
            period: self.period().map(|p| p.0),
            period_spread: self.period().map(|p| p.1),
            mean_length: mean(|d| d.length, &cycle),
            mean_volume: mean(|d| d.volume, &cycle),
            max_volume_change: left
                .iter()
                .map(|d| d.volume_change().abs())
                .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v)))),
            droplets: self.list.clone(),
        }
    }
}

/// The droplets as `report.json` gives them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DropletSummary {
    /// The dispersed phase.
    pub phase: String,
    /// Droplets that pinched off (satellites aside).
    pub pinched_off: usize,
    /// Satellites that pinched off ([`Droplet::satellite`]).
    pub satellites: usize,
    /// Droplets that reached an outlet (satellites aside).
    pub left: usize,
    /// Mean time between pinch-offs (from the second interval on), s.
    pub period: Option<f64>,
    /// Its standard deviation, s.
    pub period_spread: Option<f64>,
    /// Mean length of the droplets after the first, at their last whole output, m.
    pub mean_length: Option<f64>,
    /// Their mean volume, m³.
    pub mean_volume: Option<f64>,
    /// The largest `|V/V_pinch-off - 1|` of a droplet that reached an outlet, from pinch-off to
    /// its last whole output.
    pub max_volume_change: Option<f64>,
    /// Each droplet.
    pub droplets: Vec<Droplet>,
}

/// The dispersed phase's connected regions (fluid and buffer particles; union-find over the pair
/// lists, in slot order).
fn regions<V: Vector>(sim: &Simulation<V>, phase: usize, axis: usize) -> Vec<Region> {
    let s = &sim.state;
    let p = &s.particles;
    let n = s.len();
    let member = |i: usize| p.kind[i] != Kind::Wall && p.eos_phase[i] as usize == phase;
    let mut regions = Regions::new(n);
    let link = 1.5 * sim.spacing;
    let openings = sim.openings();
    // Members next to an outlet's buffer: a droplet leaves from the output at which it reaches
    // the buffer, whether or not a particle of it has crossed yet.
    let mut at_outlet = vec![false; n];
    for (a, next_to_outlet) in at_outlet.iter_mut().enumerate() {
        if !member(a) {
            continue;
        }
        for &b in sim.list.row(a) {
            let b = b as usize;
            let near = sim.cells.delta(p.pos[a], p.pos[b]).length() < link;
            if near && p.kind[b] == Kind::Open && openings[p.group[b] as usize].outlet {
                *next_to_outlet = true;
            }
            if member(b) && near {
                regions.join(a, b);
            }
        }
    }
    let depth = sim.depth();
    let mut index: Vec<Option<usize>> = vec![None; n];
    let mut out: Vec<(Region, f64, f64)> = Vec::new();
    for i in (0..n).filter(|&i| member(i)) {
        let root = regions.find(i);
        let k = *index[root].get_or_insert_with(|| {
            out.push((
                Region { ids: Vec::new(), fed: false, leaving: false, volume: 0.0, length: 0.0 },
                f64::INFINITY,
                f64::NEG_INFINITY,
            ));
            out.len() - 1
        });
        let (r, lo, hi) = &mut out[k];
        match p.kind[i] {
            Kind::Open => {
                if openings[p.group[i] as usize].outlet {
                    r.leaving = true;
                } else {
                    r.fed = true;
                }
            }
            _ => {
                r.leaving |= at_outlet[i];
                r.ids.push(p.id[i]);
                r.volume += p.mass[i] / s.rho[i] * depth;
                let x = p.pos[i].get(axis);
                *lo = lo.min(x);
                *hi = hi.max(x);
            }
        }
    }
    out.into_iter()
        .map(|(mut r, lo, hi)| {
            r.length = if hi >= lo { hi - lo + sim.spacing } else { 0.0 };
            r
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region(ids: std::ops::Range<u32>, fed: bool, leaving: bool, length: f64) -> Region {
        let volume = ids.len() as f64;
        Region { ids: ids.collect(), fed, leaving, volume, length }
    }

    /// A thread that sheds a droplet every two outputs: each droplet keeps its number while it
    /// travels, is counted once when it reaches the outlet, and the period is the pinch-off cycle.
    #[test]
    fn droplets_keep_their_numbers_from_pinch_off_to_the_outlet() {
        let mut d = Droplets::new(1, 0);
        // t = 0: only the thread (fed by the inlet): no droplet.
        d.advance(0.0, vec![region(0..50, true, false, 3.0)]);
        assert!(d.list.is_empty());
        // t = 1: the first droplet (ids 0..20) pinched off.
        d.advance(1.0, vec![region(20..50, true, false, 2.0), region(0..20, false, false, 1.5)]);
        assert_eq!(d.list.len(), 1);
        assert_eq!((d.list[0].pinched_at, d.list[0].volume_at_pinch_off), (1.0, 20.0));
        // t = 2: it lost a particle to a neighbour's numbering, grew by none; still droplet 0.
        d.advance(2.0, vec![region(21..50, true, false, 2.0), region(0..19, false, false, 1.4)]);
        assert_eq!(d.list.len(), 1);
        assert_eq!((d.list[0].whole_at, d.list[0].volume), (2.0, 19.0));
        // t = 3: the second pinched off (ids 21..35); the first touches the outlet.
        d.advance(
            3.0,
            vec![region(0..19, false, true, 1.4), region(21..35, false, false, 1.2), region(35..50, true, false, 1.0)],
        );
        assert_eq!(d.list.len(), 2);
        assert_eq!(d.list[0].left_at, Some(3.0));
        // Its whole volume stays the last one before the outlet.
        assert_eq!(d.list[0].volume, 19.0);
        assert!((d.list[0].volume_change() + 0.05).abs() < 1e-12);
        // t = 4, 5: the first is gone; the third pinches off at 5.
        d.advance(4.0, vec![region(21..35, false, false, 1.2), region(35..50, true, false, 1.0)]);
        d.advance(5.0, vec![region(21..35, false, false, 1.2), region(35..45, false, false, 1.0)]);
        assert_eq!(d.list.len(), 3);
        assert_eq!(d.list.iter().map(|x| x.pinched_at).collect::<Vec<_>>(), vec![1.0, 3.0, 5.0]);
        // The period skips the start-up's first interval: one interval (3 -> 5) of 2.
        assert_eq!(d.period(), Some((2.0, 0.0)));
        let s = d.summary("oil");
        assert_eq!((s.pinched_off, s.left), (3, 1));
        assert!((s.max_volume_change.unwrap() - 0.05).abs() < 1e-12);
    }

    /// A droplet that splits: the larger part keeps its number, the other is a new droplet.
    #[test]
    fn a_split_droplet_gives_a_new_number_to_the_smaller_part() {
        let mut d = Droplets::new(1, 0);
        d.advance(0.0, vec![region(0..30, false, false, 2.0)]);
        d.advance(1.0, vec![region(0..10, false, false, 0.7), region(10..30, false, false, 1.3)]);
        assert_eq!(d.list.len(), 2);
        assert_eq!(d.list[0].volume, 20.0);
        assert_eq!((d.list[1].pinched_at, d.list[1].volume_at_pinch_off), (1.0, 10.0));
    }

    /// A fragment of the neck that pinches off with a droplet is a satellite: listed, but not
    /// counted as a droplet, in the period or in the cycle's means.
    #[test]
    fn a_neck_fragment_is_a_satellite() {
        let mut d = Droplets::new(1, 0);
        d.advance(0.0, vec![region(0..100, true, false, 3.0)]);
        d.advance(1.0, vec![region(40..100, true, false, 2.0), region(0..40, false, false, 1.8)]);
        // At 2: the second droplet and a one-particle fragment between it and the thread.
        d.advance(
            2.0,
            vec![
                region(0..40, false, false, 1.8),
                region(41..80, false, false, 1.8),
                region(40..41, false, false, 0.1),
            ],
        );
        d.advance(
            3.0,
            vec![region(81..100, true, false, 1.0), region(0..40, false, true, 1.8), region(41..80, false, false, 1.8)],
        );
        d.advance(4.0, vec![region(81..95, false, false, 1.5), region(41..80, false, true, 1.8)]);
        assert_eq!(d.list.len(), 4);
        assert!(d.list[2].satellite && !d.list[3].satellite);
        let s = d.summary("oil");
        assert_eq!((s.pinched_off, s.satellites, s.left), (3, 1, 2));
        // Intervals 1 -> 2 -> 4 among the droplets: the start-up's skipped, one of 2.
        assert_eq!(d.period(), Some((2.0, 0.0)));
        assert_eq!(s.mean_volume, Some((39.0 + 14.0) / 2.0));
    }
}
