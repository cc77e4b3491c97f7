//! The register-tiled loops of every instruction set, generated once per set by one
//! macro, and the tile, panel-packing and dot-product bodies they share.

use super::{Dots, Job, KC, Product, Start, View};

/// The loops of one instruction set, every function compiled with its target features:
/// `C (+)= A·B` in blocks of [`KC`] rows of `B`, panels `W1` wide (`W2` or `W3` at the
/// right edge when they cover it), tiles of `MR` rows (8, 4, 2, 1 at the bottom edge),
/// and dot products with `DOT` partial sums. Each tile shape is its own function, so its
/// loops are unrolled and its accumulators kept in registers whatever the surrounding
/// code.
macro_rules! kernels {
    (
        $(#[$feature:meta])*
        mod $name:ident { mr: $mr:literal, widths: [$w1:literal, $w2:literal, $w3:literal], dot: $dot:literal, fma: $fma:literal }
    ) => {
        pub(super) mod $name {
            use super::{Block, Dots, Job, KC, Product, Start, View, dot_body, pack_panel, tile_body};

            const MR: usize = $mr;
            const W1: usize = $w1;
            const W2: usize = $w2;
            const W3: usize = $w3;

            $(#[$feature])*
            pub(in crate::nn::kernels) fn run(job: Job<'_>, panel: &mut Vec<f32>) {
                match job {
                    Job::Product(p) => product(p, panel),
                    Job::Dots(d) => dots(d),
                }
            }

            $(#[$feature])*
            fn dots(d: Dots<'_>) {
                let Dots { x, w, bias, out, n_in, n_out } = d;
                for (xb, ob) in x.chunks_exact(n_in).zip(out.chunks_exact_mut(n_out)) {
                    for ((y, wo), &b) in ob.iter_mut().zip(w.chunks_exact(n_in)).zip(bias) {
                        *y = b + dot_body::<$dot, $fma>(xb, wo);
                    }
                }
            }

            $(#[$feature])*
            fn product(p: Product<'_>, panel: &mut Vec<f32>) {
                let Product { m, n, k, a, b, c, rsc, csc, start } = p;
                if panel.len() < (KC + MR) * W1 {
                    panel.resize((KC + MR) * W1, 0.0);
                }
                let (edge, panel) = panel.split_at_mut(MR * W1);
                let mut p0 = 0;
                while p0 < k {
                    let kc = KC.min(k - p0);
                    let mut j0 = 0;
                    while j0 < n {
                        let left = n - j0;
                        let start = if p0 == 0 { start } else { Start::C };
                        let blk = Block { a, p0, kc, j0, nw: left.min(W1), start };
                        // One instance per way of reading `A`, so each tile has a single
                        // accumulation loop.
                        j0 += match (left > W2, left > W3, a.cs == 1) {
                            (true, _, true) => panel_pass::<W1, false>(&blk, b, c, rsc, csc, m, panel, edge),
                            (true, _, false) => panel_pass::<W1, true>(&blk, b, c, rsc, csc, m, panel, edge),
                            (false, true, true) => panel_pass::<W2, false>(&blk, b, c, rsc, csc, m, panel, edge),
                            (false, true, false) => panel_pass::<W2, true>(&blk, b, c, rsc, csc, m, panel, edge),
                            (false, false, true) => panel_pass::<W3, false>(&blk, b, c, rsc, csc, m, panel, edge),
                            (false, false, false) => panel_pass::<W3, true>(&blk, b, c, rsc, csc, m, panel, edge),
                        };
                    }
                    p0 += kc;
                }
            }

            /// Packs one panel of `B`, `W` wide, runs every row tile of `A` over it and
            /// returns `W`. `edge` is scratch for tiles that cross the right edge of `C`.
            $(#[$feature])*
            #[allow(clippy::too_many_arguments)]
            fn panel_pass<const W: usize, const ACOL: bool>(
                blk: &Block<'_>,
                b: View<'_>,
                c: &mut [f32],
                rsc: usize,
                csc: usize,
                m: usize,
                panel: &mut [f32],
                edge: &mut [f32],
            ) -> usize {
                let (edge, _) = edge.as_chunks_mut::<W>();
                let nw = blk.nw.min(W);
                let bp: &[[f32; W]] = if b.cs == 1 && b.rs == W && nw == W {
                    // `B`'s rows are exactly a panel's rows (a layer exactly one panel
                    // wide): read in place, the same values in the same order as packed.
                    &b.data[blk.p0 * W..(blk.p0 + blk.kc) * W].as_chunks::<W>().0
                } else {
                    let (bp, _) = panel.as_chunks_mut::<W>();
                    let bp = &mut bp[..blk.kc];
                    pack_panel::<W, $fma>(b, blk.p0, blk.j0, nw, bp);
                    bp
                };
                let blk = Block { nw, ..*blk };
                let mut i0 = 0;
                while i0 + MR <= m {
                    tile::<MR, W, ACOL>(&blk, i0, bp, c, rsc, csc, edge);
                    i0 += MR;
                }
                let rem = m - i0;
                if MR > 8 && rem & 8 != 0 {
                    tile::<8, W, ACOL>(&blk, i0, bp, c, rsc, csc, edge);
                    i0 += 8;
                }
                if MR > 4 && rem & 4 != 0 {
                    tile::<4, W, ACOL>(&blk, i0, bp, c, rsc, csc, edge);
                    i0 += 4;
                }
                if MR > 2 && rem & 2 != 0 {
                    tile::<2, W, ACOL>(&blk, i0, bp, c, rsc, csc, edge);
                    i0 += 2;
                }
                if rem & 1 != 0 {
                    tile::<1, W, ACOL>(&blk, i0, bp, c, rsc, csc, edge);
                }
                W
            }

            $(#[$feature])*
            #[inline(never)]
            fn tile<const R: usize, const W: usize, const ACOL: bool>(
                blk: &Block<'_>,
                i0: usize,
                bp: &[[f32; W]],
                c: &mut [f32],
                rsc: usize,
                csc: usize,
                edge: &mut [[f32; W]],
            ) {
                tile_body::<R, W, $fma, ACOL>(blk, i0, bp, c, rsc, csc, edge);
            }
        }
    };
}

kernels!(mod portable { mr: 4, widths: [8, 8, 4], dot: 8, fma: false });
#[cfg(target_arch = "x86_64")]
kernels!(#[target_feature(enable = "avx2,fma")] mod avx2 { mr: 6, widths: [16, 8, 8], dot: 8, fma: true });
#[cfg(target_arch = "x86_64")]
kernels!(
    #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
    mod avx512 { mr: 12, widths: [32, 16, 8], dot: 16, fma: true }
);

/// One panel's worth of work: rows `p0..p0 + kc` of `B` by columns `j0..j0 + nw`.
#[derive(Debug, Clone, Copy)]
struct Block<'a> {
    a: View<'a>,
    p0: usize,
    kc: usize,
    j0: usize,
    nw: usize,
    start: Start<'a>,
}

/// Copies `B[p0 + p, j0 + j]` to `bp[p][j]` for `j < nw`, zeros for `nw <= j < W`.
#[inline(always)]
fn pack_panel<const W: usize, const SIMD: bool>(b: View<'_>, p0: usize, j0: usize, nw: usize, bp: &mut [[f32; W]]) {
    let kc = bp.len();
    if b.cs == 1 {
        for (p, dst) in bp.iter_mut().enumerate() {
            let src = &b.data[(p0 + p) * b.rs + j0..];
            if nw == W {
                *dst = *src.first_chunk::<W>().unwrap();
            } else {
                dst[..nw].copy_from_slice(&src[..nw]);
                dst[nw..].fill(0.0);
            }
        }
    } else {
        if nw < W {
            bp.iter_mut().for_each(|dst| dst[nw..].fill(0.0));
        }
        let mut j = 0;
        if b.rs == 1 {
            // Column `j` of this block of `B` is contiguous: a transposing copy, 8 × 8 at a
            // time. Written as a loop of strided single stores, it compiles to scatter
            // instructions on AVX-512, which on the machines measured cost more than the
            // products the panel feeds; the vector kernels transpose in registers instead.
            while j + 8 <= nw {
                let cols: [&[f32]; 8] = std::array::from_fn(|c| &b.data[p0 + (j0 + j + c) * b.cs..][..kc]);
                for (q, rows) in bp.chunks_mut(8).enumerate() {
                    let block = if rows.len() == 8 {
                        transpose_8x8::<SIMD>(std::array::from_fn(|c| cols[c][q * 8..].first_chunk::<8>().unwrap()))
                    } else {
                        // The last block may be short: read as far as `kc`.
                        std::array::from_fn(|r| std::array::from_fn(|c| cols[c].get(q * 8 + r).copied().unwrap_or(0.0)))
                    };
                    for (dst, row) in rows.iter_mut().zip(&block) {
                        *dst[j..].first_chunk_mut::<8>().unwrap() = *row;
                    }
                }
                j += 8;
            }
        }
        for j in j..nw {
            let start = p0 * b.rs + (j0 + j) * b.cs;
            for (p, dst) in bp.iter_mut().enumerate() {
                dst[j] = b.data[start + p * b.rs];
            }
        }
    }
}

/// `out[r][c] = cols[c][r]`. `SIMD` is true only in the AVX2 and AVX-512 kernels, which
/// run after their CPU check has found AVX2: there the transpose is eight vector loads,
/// 24 shuffles and eight stores.
#[inline(always)]
fn transpose_8x8<const SIMD: bool>(cols: [&[f32; 8]; 8]) -> [[f32; 8]; 8] {
    #[cfg(target_arch = "x86_64")]
    if SIMD {
        return x86::transpose_8x8(cols);
    }
    std::array::from_fn(|r| std::array::from_fn(|c| cols[c][r]))
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::{
        __m256, _mm256_permute2f128_ps, _mm256_shuffle_ps, _mm256_unpackhi_ps, _mm256_unpacklo_ps,
    };

    /// See [`super::transpose_8x8`]; only called from the kernels compiled for AVX2 or
    /// AVX-512, after their CPU check.
    #[inline(always)]
    #[allow(unsafe_code)]
    pub(super) fn transpose_8x8(cols: [&[f32; 8]; 8]) -> [[f32; 8]; 8] {
        // SAFETY: `[f32; 8]` and `__m256` have the same size, and every bit pattern is
        // valid for both. The intrinsics need AVX, which every caller has checked for
        // (this function is inlined into the AVX2 and AVX-512 kernels only).
        unsafe {
            let r: [__m256; 8] = std::array::from_fn(|c| std::mem::transmute::<[f32; 8], __m256>(*cols[c]));
            let t0 = _mm256_unpacklo_ps(r[0], r[1]);
            let t1 = _mm256_unpackhi_ps(r[0], r[1]);
            let t2 = _mm256_unpacklo_ps(r[2], r[3]);
            let t3 = _mm256_unpackhi_ps(r[2], r[3]);
            let t4 = _mm256_unpacklo_ps(r[4], r[5]);
            let t5 = _mm256_unpackhi_ps(r[4], r[5]);
            let t6 = _mm256_unpacklo_ps(r[6], r[7]);
            let t7 = _mm256_unpackhi_ps(r[6], r[7]);
            let u0 = _mm256_shuffle_ps::<0x44>(t0, t2);
            let u1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
            let u2 = _mm256_shuffle_ps::<0x44>(t1, t3);
            let u3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
            let u4 = _mm256_shuffle_ps::<0x44>(t4, t6);
            let u5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
            let u6 = _mm256_shuffle_ps::<0x44>(t5, t7);
            let u7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
            let out = [
                _mm256_permute2f128_ps::<0x20>(u0, u4),
                _mm256_permute2f128_ps::<0x20>(u1, u5),
                _mm256_permute2f128_ps::<0x20>(u2, u6),
                _mm256_permute2f128_ps::<0x20>(u3, u7),
                _mm256_permute2f128_ps::<0x31>(u0, u4),
                _mm256_permute2f128_ps::<0x31>(u1, u5),
                _mm256_permute2f128_ps::<0x31>(u2, u6),
                _mm256_permute2f128_ps::<0x31>(u3, u7),
            ];
            out.map(|v| std::mem::transmute::<__m256, [f32; 8]>(v))
        }
    }
}

/// `a * b + c`, fused or not.
#[inline(always)]
fn madd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// Dot product with `L` partial sums (lane `l` takes the elements `l mod L` of the whole
/// chunks), summed pairwise in a fixed order, plus the tail's chain.
#[inline(always)]
fn dot_body<const L: usize, const FMA: bool>(a: &[f32], b: &[f32]) -> f32 {
    let (ca, ta) = a.as_chunks::<L>();
    let (cb, tb) = b.as_chunks::<L>();
    let mut acc = [0.0f32; L];
    for (x, y) in ca.iter().zip(cb) {
        for l in 0..L {
            acc[l] = madd::<FMA>(x[l], y[l], acc[l]);
        }
    }
    let mut width = L;
    while width > 1 {
        width /= 2;
        for l in 0..width {
            acc[l] += acc[l + width];
        }
    }
    let mut tail = 0.0;
    for (&x, &y) in ta.iter().zip(tb) {
        tail = madd::<FMA>(x, y, tail);
    }
    acc[0] + tail
}

/// Rows `i0..i0 + R` of `C` by the panel's columns: start, accumulate over the block's
/// `kc` rows of `B`, store. `A` is read a column (`ACOL`, `rs == 1`) or a row (`cs == 1`)
/// at a time. A tile that is not whole rows of `C` goes through `edge`, so that the
/// accumulators are only ever indexed by constants and stay in registers.
#[inline(always)]
fn tile_body<const R: usize, const W: usize, const FMA: bool, const ACOL: bool>(
    blk: &Block<'_>,
    i0: usize,
    bp: &[[f32; W]],
    c: &mut [f32],
    rsc: usize,
    csc: usize,
    edge: &mut [[f32; W]],
) {
    let Block { a, p0, kc, j0, nw, start } = *blk;
    let full = csc == 1 && nw == W;
    let edge = &mut edge[..R];
    let mut acc = [[0.0f32; W]; R];
    match start {
        Start::Zero => {}
        Start::C if full => {
            for r in 0..R {
                acc[r] = *c[(i0 + r) * rsc + j0..].first_chunk::<W>().unwrap();
            }
        }
        Start::C => {
            for (r, row) in edge.iter_mut().enumerate() {
                for (j, v) in row[..nw].iter_mut().enumerate() {
                    *v = c[(i0 + r) * rsc + (j0 + j) * csc];
                }
                row[nw..].fill(0.0);
            }
            acc = *edge.first_chunk::<R>().unwrap();
        }
        Start::ColBias(bias) => {
            let row = &mut edge[0];
            row[..nw].copy_from_slice(&bias[j0..j0 + nw]);
            row[nw..].fill(0.0);
            acc = [edge[0]; R];
        }
        Start::RowBias(bias) => {
            let col: &[f32; R] = bias[i0..].first_chunk::<R>().unwrap();
            for r in 0..R {
                acc[r] = [col[r]; W];
            }
        }
    }
    let bp = &bp[..kc];
    if !ACOL {
        let mut rows: [&[f32]; R] = [&[]; R];
        for (r, row) in rows.iter_mut().enumerate() {
            *row = &a.data[(i0 + r) * a.rs + p0..][..kc];
        }
        for p in 0..kc {
            let bv = &bp[p];
            for r in 0..R {
                let av = rows[r][p];
                for j in 0..W {
                    acc[r][j] = madd::<FMA>(av, bv[j], acc[r][j]);
                }
            }
        }
    } else {
        for (p, bv) in bp.iter().enumerate() {
            let av: &[f32; R] = a.data[(p0 + p) * a.cs + i0..].first_chunk::<R>().unwrap();
            for r in 0..R {
                for j in 0..W {
                    acc[r][j] = madd::<FMA>(av[r], bv[j], acc[r][j]);
                }
            }
        }
    }
    if full {
        for r in 0..R {
            *c[(i0 + r) * rsc + j0..].first_chunk_mut::<W>().unwrap() = acc[r];
        }
    } else {
        *edge.first_chunk_mut::<R>().unwrap() = acc;
        for (r, row) in edge.iter().enumerate() {
            for (j, &v) in row[..nw].iter().enumerate() {
                c[(i0 + r) * rsc + (j0 + j) * csc] = v;
            }
        }
    }
}
