//! The rectangular linear assignment solver of the centralized optimum.
//!
//! Shortest augmenting paths with dual potentials on the whole matrix: the
//! method of Jonker and Volgenant (Computing 38, 1987) and of scipy's
//! `linear_sum_assignment` (Crouse, IEEE T-AES 2016), exact on every finite
//! input, built so that the compiler vectorises its inner loops.
//!
//! 1. Start. A square matrix gets Jonker-Volgenant's column reduction (each
//!    column's dual is its least cost, and the row of that cost takes it)
//!    and reduction transfer (a row holding a single such column passes its
//!    slack to that column's dual). On a matrix with more columns than rows
//!    the column duals stay 0, as the free columns' must at the optimum:
//!    each row's dual is its least cost, and it takes that column when free
//!    (row reduction). Augmenting row reduction was tried and dropped: on
//!    the project's Euclidean matrices its bidding costs more than the
//!    searches it saves.
//! 2. Each free row then searches, by Dijkstra on reduced costs
//!    `c[i][j] - u[i] - v[j] >= 0`, the nearest free column, and the duals
//!    move so that the path's edges stay tight (scipy's update). A reached
//!    row updates every open column's distance in one pass over its row of
//!    the matrix, a loop of packed minima without branches; a scanned
//!    column's dual is set to minus infinity for the rest of the search so
//!    that the pass needs no mask. Among equally near columns a free one is
//!    taken (scipy's rule: it ends the search on tied matrices).
//! 3. The path is not recorded during the search (that would put a branch
//!    in the pass); afterwards each column on it finds the row, reached
//!    before it, that gave its distance, with the same arithmetic.
//!
//! A square matrix with columns of one cost in every row (the centralized
//! matrix pads with such columns when followers are fewer than places) is
//! first cut to its other columns, each given a row (fewer columns than
//! rows: solved transposed); the rows left over take the constant columns,
//! which cost the same whichever rows take them.
//!
//! The finiteness check of the costs runs row by row inside the start's
//! pass over the matrix, so a wide matrix is read once before the searches.

/// Why the matrix cannot be solved.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// `rows * cols` does not match the matrix.
    #[error("a {rows}x{cols} matrix needs {} costs, got {len}", rows * cols)]
    Shape {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Costs given.
        len: usize,
    },
    /// A cost is NaN or infinite.
    #[error("cost at row {row}, column {col} is not finite")]
    NotFinite {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
}

/// The assignment of least total cost of a row-major `rows x cols` matrix:
/// `min(rows, cols)` pairs `(row, col)`, sorted by row.
pub fn solve(rows: usize, cols: usize, cost: &[f64]) -> Result<Vec<(usize, usize)>, SolveError> {
    if cost.len() != rows * cols {
        return Err(SolveError::Shape {
            rows,
            cols,
            len: cost.len(),
        });
    }
    if rows == 0 || cols == 0 {
        return Ok(Vec::new());
    }
    if rows > cols {
        for (i, row) in cost.chunks_exact(cols).enumerate() {
            finite(row, i)?;
        }
        let mut t = vec![0.0; cost.len()];
        for i in 0..rows {
            for j in 0..cols {
                t[j * rows + i] = cost[i * cols + j];
            }
        }
        let mut pairs: Vec<(usize, usize)> = solve(cols, rows, &t)?
            .into_iter()
            .map(|(j, i)| (i, j))
            .collect();
        pairs.sort_unstable();
        return Ok(pairs);
    }
    let mut s = if rows == cols {
        if let Some(pairs) = without_constant_columns(rows, cost)? {
            return Ok(pairs);
        }
        Search::column_reduced(rows, cost)?
    } else {
        Search::row_reduced(rows, cols, cost)?
    };
    for i in 0..rows {
        if s.col4row[i] == NONE {
            s.augment(i);
        }
    }
    Ok(s.col4row.into_iter().enumerate().collect())
}

/// A square matrix's columns of one cost in every row (the centralized
/// matrix's padding when followers are fewer than places) cost the same
/// whichever rows take them: the optimum is that of the other columns, each
/// given its own row, with the rows left over on them. `None` when no column
/// is constant.
fn without_constant_columns(
    n: usize,
    cost: &[f64],
) -> Result<Option<Vec<(usize, usize)>>, SolveError> {
    let first = &cost[..n];
    let mut same = vec![true; n];
    for (i, row) in cost.chunks_exact(n).enumerate().skip(1) {
        for ((s, a), b) in same.iter_mut().zip(row).zip(first) {
            *s &= a == b;
        }
        if i % LANES == 0 && !same.contains(&true) {
            return Ok(None);
        }
    }
    let keep: Vec<usize> = (0..n).filter(|&j| !same[j]).collect();
    if keep.len() == n {
        return Ok(None);
    }
    for (i, row) in cost.chunks_exact(n).enumerate() {
        finite(row, i)?;
    }
    let sub: Vec<f64> = cost
        .chunks_exact(n)
        .flat_map(|row| keep.iter().map(|&j| row[j]))
        .collect();
    let mut pairs: Vec<(usize, usize)> = solve(n, keep.len(), &sub)?
        .into_iter()
        .map(|(i, j)| (i, keep[j]))
        .collect();
    let mut taken = vec![false; n];
    for &(i, _) in &pairs {
        taken[i] = true;
    }
    let spare = (0..n).filter(|&j| same[j]);
    pairs.extend((0..n).filter(|&i| !taken[i]).zip(spare));
    pairs.sort_unstable();
    Ok(Some(pairs))
}

const NONE: usize = usize::MAX;

/// Columns per step of the vectorised loops.
const LANES: usize = 8;

/// `Err` naming the first non-finite cost of row `i`.
fn finite(row: &[f64], i: usize) -> Result<(), SolveError> {
    // `c * 0` is 0 for a finite cost and NaN otherwise; the sum is NaN when
    // any cost is not finite.
    let mut acc = [0.0; LANES];
    let mut chunks = row.chunks_exact(LANES);
    for ch in &mut chunks {
        for l in 0..LANES {
            acc[l] += ch[l] * 0.0;
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|c| c * 0.0).sum();
    if (acc.iter().sum::<f64>() + tail).is_nan() {
        let col = row.iter().position(|c| !c.is_finite()).unwrap_or(0);
        return Err(SolveError::NotFinite { row: i, col });
    }
    Ok(())
}

/// The partial assignment, the duals, and one search's scratch, kept
/// between searches.
struct Search<'a> {
    cols: usize,
    cost: &'a [f64],
    u: Vec<f64>,
    v: Vec<f64>,
    col4row: Vec<usize>,
    row4col: Vec<usize>,
    /// Distance of each open column in the current search (infinite once
    /// scanned).
    shortest: Vec<f64>,
    /// `v`, with minus infinity on the columns the search has scanned.
    open_v: Vec<f64>,
    /// Scanned columns and their distances, in order.
    scanned: Vec<(usize, f64)>,
    /// Reached rows and their distances, in order: row `k > 0` was reached
    /// through the column scanned `k - 1`-th.
    visited: Vec<(usize, f64)>,
}

impl<'a> Search<'a> {
    fn new(rows: usize, cols: usize, cost: &'a [f64], u: Vec<f64>, v: Vec<f64>) -> Self {
        Search {
            cols,
            cost,
            u,
            open_v: v.clone(),
            v,
            col4row: vec![NONE; rows],
            row4col: vec![NONE; cols],
            shortest: vec![f64::INFINITY; cols],
            scanned: Vec::new(),
            visited: Vec::new(),
        }
    }

    fn row(&self, i: usize) -> &'a [f64] {
        &self.cost[i * self.cols..(i + 1) * self.cols]
    }

    fn assign(&mut self, i: usize, j: usize) {
        self.col4row[i] = j;
        self.row4col[j] = i;
    }

    /// Row reduction (more columns than rows): `v = 0`, each row's dual its
    /// least cost, and its first least column taken when free.
    fn row_reduced(rows: usize, cols: usize, cost: &'a [f64]) -> Result<Self, SolveError> {
        let mut u = vec![0.0; rows];
        let mut least = vec![0; rows];
        for (i, row) in cost.chunks_exact(cols).enumerate() {
            finite(row, i)?;
            u[i] = min(row);
            least[i] = first(row, u[i]);
        }
        let mut s = Search::new(rows, cols, cost, u, vec![0.0; cols]);
        for (i, j) in least.into_iter().enumerate() {
            if s.row4col[j] == NONE {
                s.assign(i, j);
            }
        }
        Ok(s)
    }

    /// Jonker-Volgenant's column reduction and reduction transfer (square).
    fn column_reduced(n: usize, cost: &'a [f64]) -> Result<Self, SolveError> {
        let mut v = vec![f64::INFINITY; n];
        let mut arg = vec![0; n];
        for (i, row) in cost.chunks_exact(n).enumerate() {
            finite(row, i)?;
            for ((vj, aj), &c) in v.iter_mut().zip(arg.iter_mut()).zip(row) {
                if c < *vj {
                    *vj = c;
                    *aj = i;
                }
            }
        }
        let mut s = Search::new(n, n, cost, vec![0.0; n], v);
        // Each column goes to its least row; a row that gets several keeps
        // the one of least dual (Jonker-Volgenant scan them last to first).
        let mut matches = vec![0u32; n];
        for j in (0..n).rev() {
            let i = arg[j];
            matches[i] += 1;
            if matches[i] == 1 {
                s.assign(i, j);
            } else if s.v[j] < s.v[s.col4row[i]] {
                s.row4col[s.col4row[i]] = NONE;
                s.assign(i, j);
            }
        }
        // Reduction transfer: a row with a single column lowers that
        // column's dual by its least reduced cost elsewhere.
        for i in (0..n).filter(|&i| matches[i] == 1) {
            let j1 = s.col4row[i];
            let slack = s
                .row(i)
                .iter()
                .zip(&s.v)
                .enumerate()
                .filter(|(j, _)| *j != j1)
                .map(|(_, (c, vj))| c - vj)
                .fold(f64::INFINITY, f64::min);
            if slack.is_finite() {
                s.v[j1] -= slack;
            }
        }
        // Tight on every assigned edge; a free row's reduced costs are
        // non-negative with u = 0 (v is at most each column's least cost).
        for i in 0..n {
            let j = s.col4row[i];
            if j != NONE {
                s.u[i] = cost[i * n + j] - s.v[j];
            }
        }
        s.open_v.copy_from_slice(&s.v);
        Ok(s)
    }

    /// One shortest augmenting path from the free row `cur`, the dual
    /// update and the flip of the path.
    fn augment(&mut self, cur: usize) {
        self.shortest.fill(f64::INFINITY);
        self.scanned.clear();
        self.visited.clear();
        let (mut i, mut d) = (cur, 0.0);
        loop {
            self.visited.push((i, d));
            let base = d - self.u[i];
            let row = &self.cost[i * self.cols..(i + 1) * self.cols];
            d = relax(&mut self.shortest, row, &self.open_v, base);
            let j = pick(&self.shortest, d, &self.row4col);
            self.scanned.push((j, d));
            self.shortest[j] = f64::INFINITY;
            self.open_v[j] = f64::NEG_INFINITY;
            match self.row4col[j] {
                NONE => break,
                next => i = next,
            }
        }
        // Back from the sink, before the duals move: the predecessor of the
        // column scanned t-th is a row reached at or before step t through
        // which its distance is least (the same sum `relax` formed).
        let mut t = self.scanned.len() - 1;
        loop {
            let j = self.scanned[t].0;
            let mut best = (f64::INFINITY, 0);
            for (k, &(r, dr)) in self.visited[..=t].iter().enumerate() {
                let x = (dr - self.u[r]) + (self.cost[r * self.cols + j] - self.v[j]);
                if x < best.0 {
                    best = (x, k);
                }
            }
            self.assign(self.visited[best.1].0, j);
            if best.1 == 0 {
                break;
            }
            t = best.1 - 1;
        }
        self.u[cur] += d;
        for &(r, dr) in &self.visited[1..] {
            self.u[r] += d - dr;
        }
        for &(j, dj) in &self.scanned {
            self.v[j] -= d - dj;
            self.open_v[j] = self.v[j];
        }
    }
}

/// `shortest[j] = min(shortest[j], base + (row[j] - open_v[j]))` for every
/// column; returns the least `shortest`. Columns with `open_v` minus
/// infinity stay infinite.
fn relax(shortest: &mut [f64], row: &[f64], open_v: &[f64], base: f64) -> f64 {
    let mut lo = [f64::INFINITY; LANES];
    let mut s = shortest.chunks_exact_mut(LANES);
    let mut c = row.chunks_exact(LANES);
    let mut w = open_v.chunks_exact(LANES);
    for ((s, c), w) in (&mut s).zip(&mut c).zip(&mut w) {
        for l in 0..LANES {
            let r = base + (c[l] - w[l]);
            s[l] = if r < s[l] { r } else { s[l] };
            lo[l] = if s[l] < lo[l] { s[l] } else { lo[l] };
        }
    }
    let mut best = lo
        .iter()
        .fold(f64::INFINITY, |a, &b| if b < a { b } else { a });
    let rest = s
        .into_remainder()
        .iter_mut()
        .zip(c.remainder())
        .zip(w.remainder());
    for ((s, c), w) in rest {
        let r = base + (c - w);
        if r < *s {
            *s = r;
        }
        if *s < best {
            best = *s;
        }
    }
    best
}

/// A column whose `shortest` is `best` (the least of them): the first free
/// one if any, else the first.
fn pick(shortest: &[f64], best: f64, row4col: &[usize]) -> usize {
    let mut found = NONE;
    let mut check = |j: usize| {
        if shortest[j] == best {
            if row4col[j] == NONE {
                return Some(j);
            }
            if found == NONE {
                found = j;
            }
        }
        None
    };
    let chunks = shortest.chunks_exact(LANES);
    let m = shortest.len() - chunks.remainder().len();
    for (k, ch) in chunks.enumerate() {
        // The chunk's least by a tree of packed minima: no branch per column.
        if min8(ch) <= best {
            for j in k * LANES..(k + 1) * LANES {
                if let Some(j) = check(j) {
                    return j;
                }
            }
        }
    }
    for j in m..shortest.len() {
        if let Some(j) = check(j) {
            return j;
        }
    }
    found
}

fn min8(ch: &[f64]) -> f64 {
    let m = |a: f64, b: f64| if b < a { b } else { a };
    m(
        m(m(ch[0], ch[1]), m(ch[2], ch[3])),
        m(m(ch[4], ch[5]), m(ch[6], ch[7])),
    )
}

/// The least of `row` (finite, not empty).
fn min(row: &[f64]) -> f64 {
    let mut lo = [f64::INFINITY; LANES];
    let chunks = row.chunks_exact(LANES);
    let rest = chunks.remainder();
    for ch in chunks {
        for l in 0..LANES {
            lo[l] = if ch[l] < lo[l] { ch[l] } else { lo[l] };
        }
    }
    lo.iter()
        .chain(rest)
        .fold(f64::INFINITY, |a, &b| if b < a { b } else { a })
}

/// The first column of `row` that costs `x` (which one does).
fn first(row: &[f64], x: f64) -> usize {
    let chunks = row.chunks_exact(LANES);
    let m = row.len() - chunks.remainder().len();
    for (k, ch) in chunks.enumerate() {
        if min8(ch) <= x {
            return k * LANES + ch.iter().position(|c| *c == x).unwrap_or(0);
        }
    }
    m + row[m..].iter().position(|c| *c == x).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn total(cost: &[f64], cols: usize, pairs: &[(usize, usize)]) -> f64 {
        pairs.iter().map(|(i, j)| cost[i * cols + j]).sum()
    }

    fn lcg(seed: u64) -> impl FnMut() -> f64 {
        let mut seed = seed;
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as f64 / (1u64 << 31) as f64
        }
    }

    /// The solver's pairs are a valid assignment of the dense optimum.
    fn check(rows: usize, cols: usize, cost: &[f64]) {
        let got = solve(rows, cols, cost).unwrap();
        assert_eq!(got.len(), rows.min(cols));
        let best = lsap::get_assigned_cost(rows, cols, &cost.to_vec(), false).unwrap();
        let t = total(cost, cols, &got);
        assert!(
            (t - best).abs() <= 1e-9 * (1.0 + best.abs()),
            "{rows}x{cols}: {t} vs {best}"
        );
        let mut r: Vec<usize> = got.iter().map(|p| p.0).collect();
        let mut c: Vec<usize> = got.iter().map(|p| p.1).collect();
        assert!(r.windows(2).all(|w| w[0] < w[1]), "sorted by row");
        r.dedup();
        c.sort_unstable();
        c.dedup();
        assert_eq!((r.len(), c.len()), (got.len(), got.len()));
        assert!(r.iter().all(|&i| i < rows) && c.iter().all(|&j| j < cols));
    }

    #[test]
    fn agrees_with_the_dense_solver_on_awkward_matrices() {
        let mut next = lcg(7);
        for (rows, cols) in [
            (1, 1),
            (1, 9),
            (3, 3),
            (5, 40),
            (40, 5),
            (30, 30),
            (17, 17),
            (20, 200),
            (64, 64),
            (63, 65),
        ] {
            for kind in 0..4 {
                let cost: Vec<f64> = (0..rows * cols)
                    .map(|_| {
                        let x = next();
                        match kind {
                            0 => x * 1000.0,
                            1 => (x * 4.0).floor(),
                            // Negative costs.
                            2 => x * 1000.0 - 700.0,
                            // All equal.
                            _ => 5.0,
                        }
                    })
                    .collect();
                check(rows, cols, &cost);
            }
        }
    }

    #[test]
    fn agrees_with_the_dense_solver_on_clustered_euclidean_matrices() {
        // Places in tight groups of 5, followers spread out: the shape of
        // the centralized matrix, square and wide, one square with padding
        // columns of one large cost each (places left empty).
        let mut next = lcg(11);
        for (groups, cols, padding) in [
            (40, 200, 0),
            (40, 300, 0),
            (60, 300, 0),
            (20, 100, 0),
            (40, 200, 60),
            (30, 151, 0),
        ] {
            let rows = groups * 5;
            let centres: Vec<(f64, f64)> = (0..groups).map(|_| (next(), next())).collect();
            let places: Vec<(f64, f64)> = (0..rows)
                .map(|i| {
                    let (x, y) = centres[i / 5];
                    (x + 0.01 * next(), y + 0.01 * next())
                })
                .collect();
            let followers: Vec<(f64, f64)> = (0..cols).map(|_| (next(), next())).collect();
            let cost: Vec<f64> = places
                .iter()
                .flat_map(|p| {
                    followers.iter().enumerate().map(move |(j, f)| {
                        if j >= cols - padding {
                            1e6 + j as f64
                        } else {
                            ((p.0 - f.0).powi(2) + (p.1 - f.1).powi(2)).sqrt()
                        }
                    })
                })
                .collect();
            check(rows, cols, &cost);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(solve(2, 2, &[1.0]), Err(SolveError::Shape { .. })));
        assert_eq!(
            solve(1, 2, &[1.0, f64::NAN]),
            Err(SolveError::NotFinite { row: 0, col: 1 })
        );
        let mut big = vec![1.0; 3 * 20];
        big[2 * 20 + 13] = f64::INFINITY;
        for (rows, cols) in [(3, 20), (20, 3)] {
            assert_eq!(
                solve(rows, cols, &big),
                Err(SolveError::NotFinite {
                    row: 53 / cols,
                    col: 53 % cols
                }),
                "{rows}x{cols}"
            );
        }
        let mut square = vec![0.5; 16 * 16];
        square[5 * 16 + 9] = f64::NEG_INFINITY;
        assert_eq!(
            solve(16, 16, &square),
            Err(SolveError::NotFinite { row: 5, col: 9 })
        );
        assert_eq!(solve(0, 3, &[]), Ok(vec![]));
    }
}
