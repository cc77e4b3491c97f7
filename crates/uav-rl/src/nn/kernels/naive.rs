//! The straightforward loops: the reference the tiled kernels are tested and measured
//! against.

/// `out[b, o] = sum_i x[b, i] w[o, i] + bias[o]`, one dot product per element.
pub fn dense_forward(x: &[f32], w: &[f32], bias: &[f32], out: &mut [f32], batch: usize, n_in: usize, n_out: usize) {
    for b in 0..batch {
        let xb = &x[b * n_in..(b + 1) * n_in];
        let ob = &mut out[b * n_out..(b + 1) * n_out];
        for o in 0..n_out {
            ob[o] = dot(xb, &w[o * n_in..(o + 1) * n_in]) + bias[o];
        }
    }
}

/// `gw[o, i] += sum_b delta[b, o] x[b, i]` and `gb[o] += sum_b delta[b, o]`, one
/// `axpy` per nonzero `delta[b, o]`.
pub fn dense_backward_params(
    x: &[f32],
    delta: &[f32],
    gw: &mut [f32],
    gb: &mut [f32],
    batch: usize,
    n_in: usize,
    n_out: usize,
) {
    for b in 0..batch {
        let xb = &x[b * n_in..(b + 1) * n_in];
        let db = &delta[b * n_out..(b + 1) * n_out];
        for o in 0..n_out {
            let d = db[o];
            if d != 0.0 {
                axpy(d, xb, &mut gw[o * n_in..(o + 1) * n_in]);
            }
            gb[o] += d;
        }
    }
}

/// `dx[b, i] = sum_o delta[b, o] w[o, i]`, one `axpy` per nonzero `delta[b, o]`.
pub fn dense_backward_input(delta: &[f32], w: &[f32], dx: &mut [f32], batch: usize, n_in: usize, n_out: usize) {
    dx.fill(0.0);
    for b in 0..batch {
        let db = &delta[b * n_out..(b + 1) * n_out];
        let xb = &mut dx[b * n_in..(b + 1) * n_in];
        for o in 0..n_out {
            let d = db[o];
            if d != 0.0 {
                axpy(d, &w[o * n_in..(o + 1) * n_in], xb);
            }
        }
    }
}

const LANES: usize = 8;

/// Dot product with eight partial sums combined in a fixed order.
#[inline]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    debug_assert_eq!(a.len(), b.len());
    let mut acc = [0.0f32; LANES];
    let ca = a.chunks_exact(LANES);
    let cb = b.chunks_exact(LANES);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..LANES {
            acc[l] += x[l] * y[l];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

/// `y += a * x`.
#[inline]
pub fn axpy(a: f32, x: &[f32], y: &mut [f32]) {
    debug_assert_eq!(x.len(), y.len());
    for (yi, &xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}
