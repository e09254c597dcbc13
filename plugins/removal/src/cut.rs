//! Minimum s–t cuts of small graphs: what the click selection ([`crate::select`]) labels with.
//!
//! Dinic's algorithm (Dinic, "Algorithm for solution of a problem of maximum flow in networks
//! with power estimation", 1970): breadth-first levels from the source in the residual graph,
//! then blocking flows along level-increasing paths, until the sink is out of reach. The cut is
//! the set of nodes the source still reaches. Capacities are `f32` and non-negative; a residual
//! capacity at or below [`SATURATED`] counts as none, so the loop ends on rounding residues. The
//! blocking flow walks paths with an explicit stack: a grid's augmenting paths can be thousands
//! of nodes long.

/// A residual capacity this small is treated as zero (the costs the selection cuts are of
/// order 1–1000).
pub const SATURATED: f32 = 1e-6;

/// A flow network of `n` nodes plus a source and a sink, with edges in both directions.
#[derive(Clone, Debug)]
pub struct Network {
    n: usize,
    /// First outgoing edge of each node (`NONE` when it has none), then each edge's next.
    first: Vec<u32>,
    next: Vec<u32>,
    to: Vec<u32>,
    residual: Vec<f32>,
}

const NONE: u32 = u32::MAX;

impl Network {
    /// A network of `n` inner nodes (`0..n`); the source is `n`, the sink `n + 1`.
    pub fn new(n: usize) -> Network {
        Network {
            n,
            first: vec![NONE; n + 2],
            next: Vec::new(),
            to: Vec::new(),
            residual: Vec::new(),
        }
    }

    pub fn source(&self) -> usize {
        self.n
    }

    pub fn sink(&self) -> usize {
        self.n + 1
    }

    /// An edge `a → b` of capacity `forward` and `b → a` of capacity `backward` (an undirected
    /// edge has both equal). Negative and NaN capacities count as zero.
    pub fn connect(&mut self, a: usize, b: usize, forward: f32, backward: f32) {
        for (from, to, cap) in [(a, b, forward), (b, a, backward)] {
            let edge = self.to.len() as u32;
            self.to.push(to as u32);
            self.residual.push(if cap > 0.0 { cap } else { 0.0 });
            self.next.push(self.first[from]);
            self.first[from] = edge;
        }
    }

    /// Pushes the maximum flow from the source to the sink; returns its value and, for each
    /// inner node, whether it lies on the source's side of a minimum cut.
    pub fn min_cut(&mut self) -> (f64, Vec<bool>) {
        let (s, t) = (self.source(), self.sink());
        let mut total = 0.0_f64;
        let mut level = vec![u32::MAX; self.n + 2];
        let mut queue = Vec::with_capacity(self.n + 2);
        let mut cursor = vec![NONE; self.n + 2];
        let mut path: Vec<u32> = Vec::new();
        loop {
            self.levels(s, &mut level, &mut queue);
            if level[t] == u32::MAX {
                break;
            }
            cursor.copy_from_slice(&self.first);
            // Blocking flow: advance along level-increasing residual edges, retreat from dead
            // ends (their cursor moves on), augment when the sink is reached.
            let mut node = s;
            loop {
                if node == t {
                    let push = path
                        .iter()
                        .map(|&e| self.residual[e as usize])
                        .fold(f32::INFINITY, f32::min);
                    for &e in &path {
                        self.residual[e as usize] -= push;
                        self.residual[(e ^ 1) as usize] += push;
                    }
                    total += f64::from(push);
                    // Back to the tail of the first saturated edge.
                    let cut = path
                        .iter()
                        .position(|&e| self.residual[e as usize] <= SATURATED)
                        .unwrap_or(0);
                    path.truncate(cut);
                    node = path.last().map_or(s, |&e| self.to[e as usize] as usize);
                    continue;
                }
                let mut e = cursor[node];
                while e != NONE {
                    let v = self.to[e as usize] as usize;
                    if self.residual[e as usize] > SATURATED && level[v] == level[node] + 1 {
                        break;
                    }
                    e = self.next[e as usize];
                }
                cursor[node] = e;
                if e == NONE {
                    // A dead end: nothing more goes through this node in this phase.
                    if node == s {
                        break;
                    }
                    level[node] = u32::MAX;
                    let Some(back) = path.pop() else { break };
                    node = self.to[(back ^ 1) as usize] as usize;
                    continue;
                }
                path.push(e);
                node = self.to[e as usize] as usize;
            }
        }
        // The source's side: what it reaches through residual edges.
        self.levels(s, &mut level, &mut queue);
        let side = level[..self.n].iter().map(|&l| l != u32::MAX).collect();
        (total, side)
    }

    /// Breadth-first distances from `from` through residual edges (`u32::MAX`: unreached).
    fn levels(&self, from: usize, level: &mut [u32], queue: &mut Vec<usize>) {
        level.fill(u32::MAX);
        queue.clear();
        level[from] = 0;
        queue.push(from);
        let mut head = 0;
        while head < queue.len() {
            let u = queue[head];
            head += 1;
            let mut e = self.first[u];
            while e != NONE {
                let v = self.to[e as usize] as usize;
                if self.residual[e as usize] > SATURATED && level[v] == u32::MAX {
                    level[v] = level[u] + 1;
                    queue.push(v);
                }
                e = self.next[e as usize];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The classic six-node example (CLRS figure 26.1): the maximum flow is 23.
    #[test]
    fn a_textbook_network_carries_its_known_maximum() {
        // s = 6, t = 7; inner v1..v4 = 0..3; 4 and 5 unused.
        let mut net = Network::new(6);
        let (s, t) = (net.source(), net.sink());
        for (a, b, c) in [
            (s, 0, 16.0),
            (s, 1, 13.0),
            (1, 0, 4.0),
            (0, 2, 12.0),
            (2, 1, 9.0),
            (1, 3, 14.0),
            (3, 2, 7.0),
            (2, t, 20.0),
            (3, t, 4.0),
        ] {
            net.connect(a, b, c, 0.0);
        }
        let (flow, side) = net.min_cut();
        assert!((flow - 23.0).abs() < 1e-9, "{flow}");
        assert_eq!(&side[..4], &[true, true, false, true]);
        assert!(
            !side[4] && !side[5],
            "unconnected nodes are not the source's"
        );
    }

    /// On random small networks the flow equals the cheapest of all 2^n cuts, and the side it
    /// returns costs exactly that.
    #[test]
    fn random_networks_match_the_brute_force_minimum_cut() {
        let mut state = 0x2545_F491_4F6C_DD1D_u64;
        let mut random = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        for case in 0..200 {
            let n = 1 + case % 9;
            let mut edges = Vec::new();
            for a in 0..n + 2 {
                for b in 0..n + 2 {
                    if a != b && random() < 0.4 {
                        // Some zero and some huge capacities among them.
                        let c = match (random() * 10.0) as u32 {
                            0 => 0.0,
                            1 => 1e6,
                            _ => random() * 10.0,
                        };
                        edges.push((a, b, c));
                    }
                }
            }
            let mut net = Network::new(n);
            for &(a, b, c) in &edges {
                net.connect(a, b, c, 0.0);
            }
            let cost = |side: &dyn Fn(usize) -> bool| -> f64 {
                edges
                    .iter()
                    .filter(|&&(a, b, _)| side(a) && !side(b))
                    .map(|&(_, _, c)| f64::from(c))
                    .sum()
            };
            let (s, t) = (net.source(), net.sink());
            let best = (0..1u32 << n)
                .map(|bits| cost(&|v| v == s || (v != t && v < n && bits >> v & 1 == 1)))
                .fold(f64::INFINITY, f64::min);
            let (flow, side) = net.min_cut();
            let tolerance = 1e-4 * best.max(1.0);
            assert!(
                (flow - best).abs() < tolerance,
                "case {case}: {flow} vs {best}"
            );
            let ours = cost(&|v| v == s || (v != t && v < n && side[v]));
            assert!(
                (ours - best).abs() < tolerance,
                "case {case}: {ours} vs {best}"
            );
        }
    }

    /// Bad capacities (negative, NaN) carry nothing; a source without edges cuts nothing.
    #[test]
    fn negative_and_nan_capacities_carry_nothing() {
        let mut net = Network::new(2);
        let (s, t) = (net.source(), net.sink());
        net.connect(s, 0, -5.0, f32::NAN);
        net.connect(0, t, f32::NAN, 1.0);
        net.connect(s, 1, 2.0, 0.0);
        let (flow, side) = net.min_cut();
        assert_eq!(flow, 0.0);
        assert_eq!(side, vec![false, true]);
        let (flow, side) = Network::new(0).min_cut();
        assert_eq!((flow, side.len()), (0.0, 0));
    }
}
