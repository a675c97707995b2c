//! A search tree stored as flat arrays (struct of arrays): no allocation per node or query
//! beyond the amortized growth of the arrays.

/// Parent of a root.
pub(crate) const NONE: u32 = u32::MAX;

pub(crate) struct Tree {
    dim: usize,
    /// Node `i` is `coords[i * dim..(i + 1) * dim]`.
    coords: Vec<f64>,
    /// Parent index (always smaller than the child's) or [`NONE`].
    pub parent: Vec<u32>,
    /// Goal index of the node's root.
    pub root: Vec<u32>,
    /// Nodes cut off by a failed verification are dead: skipped by [`Tree::nearest`].
    alive: Vec<bool>,
    any_dead: bool,
    /// Number of roots.
    pub roots: usize,
}

impl Tree {
    pub fn new(dim: usize, capacity: usize) -> Self {
        Tree {
            dim,
            coords: Vec::with_capacity(capacity * dim),
            parent: Vec::with_capacity(capacity),
            root: Vec::with_capacity(capacity),
            alive: Vec::with_capacity(capacity),
            any_dead: false,
            roots: 0,
        }
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    #[inline]
    pub fn q(&self, i: usize) -> &[f64] {
        &self.coords[i * self.dim..(i + 1) * self.dim]
    }

    /// Adds a node; `parent = NONE` adds a root with goal index `root`, otherwise the node
    /// inherits its parent's root.
    pub fn push(&mut self, q: &[f64], parent: u32, root: u32) -> usize {
        debug_assert_eq!(q.len(), self.dim);
        self.coords.extend_from_slice(q);
        self.parent.push(parent);
        if parent == NONE {
            self.roots += 1;
            self.root.push(root);
        } else {
            self.root.push(self.root[parent as usize]);
        }
        self.alive.push(true);
        self.len() - 1
    }

    /// The live node nearest to `q` in the metric with squared weights `w2` (linear scan;
    /// ties go to the lowest index). The tree must have a live node (roots never die).
    #[inline]
    pub fn nearest(&self, q: &[f64], w2: &[f64]) -> usize {
        let mut best = f64::INFINITY;
        let mut best_i = 0;
        for (i, c) in self.coords.chunks_exact(self.dim).enumerate() {
            let mut d = 0.0;
            for k in 0..self.dim {
                let e = c[k] - q[k];
                d += w2[k] * e * e;
            }
            if d < best && (!self.any_dead || self.alive[i]) {
                best = d;
                best_i = i;
            }
        }
        best_i
    }

    /// Marks `child` and all its descendants dead (children always have larger indices than
    /// their parents, so one forward pass suffices).
    pub fn kill_subtree(&mut self, child: usize) {
        if self.parent[child] == NONE {
            return;
        }
        self.any_dead = true;
        self.alive[child] = false;
        for i in child + 1..self.len() {
            let p = self.parent[i];
            if p != NONE && !self.alive[p as usize] {
                self.alive[i] = false;
            }
        }
    }
}
