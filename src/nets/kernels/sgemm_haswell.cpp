#include "nets/kernels/sgemm_haswell.h"

#include "nets/kernels/avx512_lanes.h"
#include "nets/kernels/elementwise.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

namespace chdqn::sgemm_haswell {
namespace {

// OpenBLAS 0.3.21, param.h for HASWELL (x86-64, not Windows): SGEMM_DEFAULT_P, _Q, _UNROLL_M,
// _UNROLL_N. GEMM_R (thousands of columns) never splits this project's shapes.
constexpr int64_t kP = 320;
constexpr int64_t kQ = 320;
constexpr int64_t kUnrollM = 8;
constexpr int64_t kUnrollN = 4;
using avx512::kLanes;
using avx512::tail_lanes;

// level3.c's blocking of a dimension of `size` by `block` (P for M, Q for K).
int64_t next_block(int64_t size, int64_t block) {
  if (size >= 2 * block) return block;
  if (size > block) return (size / 2 + kUnrollM - 1) / kUnrollM * kUnrollM;
  return size;
}

// Marks the split elements of one kernel call: m kernel rows (our columns r0..) by n kernel
// columns (our rows c0..), as sgemm_kernel_8x4_haswell_2.c tiles them.
void mark_kernel(int64_t m, int64_t n, int64_t r0, int64_t c0, int64_t cols,
                 std::vector<uint8_t>& split) {
  auto set = [&](int64_t r_from, int64_t r_to, int64_t c_from, int64_t c_to) {
    for (int64_t c = c_from; c < c_to; ++c) {
      for (int64_t r = r_from; r < r_to; ++r) split[(c0 + c) * cols + r0 + r] = 1;
    }
  };
  int64_t c = 0;
  auto group = [&](int64_t width) {
    if (width == 12 && m >= 16) {
      // COMPUTE_n12: H_m8n6 (left six columns, rows 0-7, split), then R_m16n6 / L_m16n6 pairs of
      // 8-row panels (single) alternating sides, and T_m8n6 (split) for the last panel of a side.
      int64_t left_panel = 1, right_panel = 0, remaining = m;
      set(0, 8, c, c + 6);
      while (true) {
        right_panel += 2;
        remaining -= 8;
        if (remaining < 16) {
          set(8 * left_panel, 8 * left_panel + 8, c, c + 6);
          break;
        }
        left_panel += 2;
        remaining -= 8;
        if (remaining < 16) {
          set(8 * right_panel, 8 * right_panel + 8, c + 6, c + 12);
          break;
        }
      }
    } else if (width == 4) {
      set(0, m / 8 * 8, c, c + 4);  // COMPUTE_m8n4 (the m4 / m2 / m1 rows are single)
    }
    c += width;  // widths 12 (m < 16), 8, 2, 1: COMPUTE_SIMPLE, single
  };
  int64_t count = n;
  for (; count > 11; count -= 12) group(12);
  for (; count > 7; count -= 8) group(8);
  for (; count > 3; count -= 4) group(4);
  for (; count > 1; count -= 2) group(2);
  if (count > 0) group(1);
}

}  // namespace

std::vector<std::pair<int64_t, int64_t>> depth_blocks(int64_t depth) {
  std::vector<std::pair<int64_t, int64_t>> blocks;
  for (int64_t start = 0; start < depth;) {
    const int64_t length = next_block(depth - start, kQ);
    blocks.emplace_back(start, length);
    start += length;
  }
  return blocks;
}

std::vector<uint8_t> split_map(int64_t rows, int64_t cols) {
  std::vector<uint8_t> split(static_cast<std::size_t>(rows * cols), 0);
  const int64_t m = cols, n = rows;  // the BLAS call's M and N
  const int64_t first_rows = next_block(m, kP);
  // The first block of kernel rows meets the columns kernel call by kernel call (12 while at
  // least 12 remain, else 4 while more than 4 remain, else the rest); later blocks all at once.
  for (int64_t jjs = 0; jjs < n;) {
    int64_t width = n - jjs;
    if (width >= 3 * kUnrollN) {
      width = 3 * kUnrollN;
    } else if (width > kUnrollN) {
      width = kUnrollN;
    }
    mark_kernel(first_rows, width, 0, jjs, cols, split);
    jjs += width;
  }
  for (int64_t is = first_rows; is < m;) {
    const int64_t block = next_block(m - is, kP);
    mark_kernel(block, n, is, 0, cols, split);
    is += block;
  }
  return split;
}

bool supported() { return __builtin_cpu_supports("avx512f"); }

Plan make_plan(int64_t rows, int64_t cols) {
  Plan plan{.rows = rows, .cols = cols, .vectors = (cols + kLanes - 1) / kLanes};
  const std::vector<uint8_t> map = split_map(rows, cols);
  std::vector<std::vector<uint16_t>> row_masks(static_cast<std::size_t>(rows),
                                               std::vector<uint16_t>(plan.vectors, 0));
  for (int64_t i = 0; i < rows; ++i) {
    for (int64_t j = 0; j < cols; ++j) {
      if (map[i * cols + j] != 0) row_masks[i][j / kLanes] |= 1U << (j % kLanes);
    }
  }
  // Rows with the same masks form a group (in first-row order), so a tile of rows has one
  // pattern and its inner loop needs no masks.
  std::vector<std::vector<uint16_t>> patterns;
  std::vector<std::vector<int64_t>> members;
  for (int64_t i = 0; i < rows; ++i) {
    auto it = std::find(patterns.begin(), patterns.end(), row_masks[i]);
    if (it == patterns.end()) {
      patterns.push_back(row_masks[i]);
      members.emplace_back();
      it = patterns.end() - 1;
    }
    members[it - patterns.begin()].push_back(i);
  }
  plan.group_start.push_back(0);
  for (std::size_t g = 0; g < patterns.size(); ++g) {
    plan.order.insert(plan.order.end(), members[g].begin(), members[g].end());
    plan.group_start.push_back(static_cast<int64_t>(plan.order.size()));
    plan.masks.insert(plan.masks.end(), patterns[g].begin(), patterns[g].end());
  }
  plan.all_single = std::all_of(map.begin(), map.end(), [](uint8_t x) { return x == 0; });
  return plan;
}

namespace {

// How the elements of one 16-lane vector of a tile are summed.
enum class Sum { kSingle, kSplit, kMixed };  // all in one chain, all in two, some of each

// One contraction step of a tile (below): A(i, p) times the row B(p, j0 ..) added to each
// vector's chains. kSingle: `one`; kSplit: `even` or `odd` by the step's parity; kMixed: `one`
// holds the single lanes' chain and the split lanes' even chain (an even step adds to all its
// lanes), `odd` the split lanes' odd chain (an odd step adds to `one`'s single lanes only).
template <int R, int V, Sum S0, Sum S1, bool Odd>
__attribute__((target("avx512f"), always_inline)) inline void step(
    const float* const (&a)[R], int64_t a_offset, const float* b, __mmask16 lane0, __mmask16 lane1,
    __mmask16 single0, __mmask16 single1, __m512 (&one)[R][V], __m512 (&even)[R][V],
    __m512 (&odd)[R][V]) {
  constexpr Sum kSum[2] = {S0, S1};
  __m512 y[V];
  y[0] = _mm512_maskz_loadu_ps(lane0, b);
  if constexpr (V == 2) y[1] = _mm512_maskz_loadu_ps(lane1, b + kLanes);
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
    const __m512 x = _mm512_set1_ps(a[r][a_offset]);
#pragma GCC unroll 2
    for (int v = 0; v < V; ++v) {
      if (kSum[v] == Sum::kSingle) {
        one[r][v] = _mm512_fmadd_ps(x, y[v], one[r][v]);
      } else if (kSum[v] == Sum::kSplit) {
        if constexpr (Odd) {
          odd[r][v] = _mm512_fmadd_ps(x, y[v], odd[r][v]);
        } else {
          even[r][v] = _mm512_fmadd_ps(x, y[v], even[r][v]);
        }
      } else if constexpr (Odd) {
        one[r][v] = _mm512_mask3_fmadd_ps(x, y[v], one[r][v], v == 0 ? single0 : single1);
        odd[r][v] = _mm512_fmadd_ps(x, y[v], odd[r][v]);
      } else {
        one[r][v] = _mm512_fmadd_ps(x, y[v], one[r][v]);
      }
    }
  }
}

// Where a tile's sums go (see gemm()): `init` (bias j0 .. or nullptr: 0) for the first block,
// C itself for later ones; after the last block the epilogue.
struct Finish {
  const float* init;
  bool first, last;
  Epilogue epilogue;
};

// A vector of block sums into C (columns j0 + 16 v ..): added to init (first block) or C, then
// the epilogue (last block; y: the ReLU outputs at the same place).
__attribute__((target("avx512f"), always_inline)) inline void store(__m512 sum, float* c,
                                                                    const float* y, __mmask16 lane,
                                                                    int v, const Finish& f) {
  const __m512 zero = _mm512_setzero_ps();
  __m512 base = zero;
  if (!f.first) {
    base = _mm512_maskz_loadu_ps(lane, c);
  } else if (f.init != nullptr) {
    base = _mm512_maskz_loadu_ps(lane, f.init + v * kLanes);
  }
  __m512 out = _mm512_add_ps(sum, base);
  if (f.last && f.epilogue == Epilogue::kRelu) {  // x < 0 ? 0 : x
    out = _mm512_mask_mov_ps(out, _mm512_cmp_ps_mask(out, zero, _CMP_LT_OQ), zero);
  } else if (f.last && f.epilogue == Epilogue::kReluGrad) {  // y <= 0 ? 0 : g
    const __m512 yv = _mm512_maskz_loadu_ps(lane, y);
    out = _mm512_mask_mov_ps(out, _mm512_cmp_ps_mask(yv, zero, _CMP_LE_OQ), zero);
  }
  _mm512_mask_storeu_ps(c, lane, out);
}

// R rows by V vectors of 16 columns, one contraction block of `length` steps:
//   a[r] + p * a_col   the rows' A(i, p0 + p);  b + p * ldb   B(p0 + p, j0 ..);
//   c[r], y[r]         the rows' C(i, j0 ..) and (kReluGrad) the ReLU outputs Y(i, j0 ..).
// kSingle vectors accumulate in `one`, kSplit ones in `even` / `odd`, kMixed ones in `one` and
// `odd` (see step()), the split lanes' two chains added at the end.
template <int R, int V, Sum S0, Sum S1>
__attribute__((target("avx512f"))) void tile(const float* const (&a)[R], int64_t a_col,
                                             const float* b, int64_t ldb, int64_t length,
                                             const __mmask16 (&lanes)[2],
                                             const __mmask16 (&split)[2], float* const (&c)[R],
                                             const float* const (&y)[R], const Finish& f) {
  constexpr Sum kSum[2] = {S0, S1};
  constexpr bool kAnySplit = S0 != Sum::kSingle || (V == 2 && S1 != Sum::kSingle);
  __m512 one[R][V], even[R][V], odd[R][V];
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 2
    for (int v = 0; v < V; ++v) {
      one[r][v] = _mm512_setzero_ps();
      even[r][v] = _mm512_setzero_ps();
      odd[r][v] = _mm512_setzero_ps();
    }
  }
  const __mmask16 lane0 = lanes[0], lane1 = lanes[1];
  const auto single0 = static_cast<__mmask16>(~split[0]),
             single1 = static_cast<__mmask16>(~split[1]);
  int64_t p = 0;
  if constexpr (kAnySplit) {
    for (const int64_t paired = length / 8 * 8; p < paired; p += 2) {
      step<R, V, S0, S1, false>(a, p * a_col, b + p * ldb, lane0, lane1, single0, single1, one,
                                even, odd);
      step<R, V, S0, S1, true>(a, (p + 1) * a_col, b + (p + 1) * ldb, lane0, lane1, single0,
                               single1, one, even, odd);
    }
  }
  for (; p < length; ++p) {
    step<R, V, S0, S1, false>(a, p * a_col, b + p * ldb, lane0, lane1, single0, single1, one, even,
                              odd);
  }
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 2
    for (int v = 0; v < V; ++v) {
      const __mmask16 lane = v == 0 ? lane0 : lane1;
      __m512 sum;
      if (kSum[v] == Sum::kSingle) {
        sum = one[r][v];
      } else if (kSum[v] == Sum::kSplit) {
        sum = _mm512_add_ps(even[r][v], odd[r][v]);
      } else {
        sum = _mm512_mask_blend_ps(split[v], one[r][v], _mm512_add_ps(one[r][v], odd[r][v]));
      }
      store(sum, c[r] + v * kLanes, y[r] != nullptr ? y[r] + v * kLanes : nullptr, lane, v, f);
    }
  }
}

// R rows by V <= 4 vectors, every element in one chain (the common case: twice the vectors of
// tile(), so more independent chains in flight).
template <int R, int V>
__attribute__((target("avx512f"))) void tile_single(const float* const (&a)[R], int64_t a_col,
                                                    const float* b, int64_t ldb, int64_t length,
                                                    const __mmask16 (&lanes)[4],
                                                    float* const (&c)[R],
                                                    const float* const (&y)[R], const Finish& f) {
  __m512 one[R][V];
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int v = 0; v < V; ++v) one[r][v] = _mm512_setzero_ps();
  }
  for (int64_t p = 0; p < length; ++p) {
    __m512 x[V];
#pragma GCC unroll 4
    for (int v = 0; v < V; ++v) x[v] = _mm512_maskz_loadu_ps(lanes[v], b + p * ldb + v * kLanes);
#pragma GCC unroll 4
    for (int r = 0; r < R; ++r) {
      const __m512 w = _mm512_set1_ps(a[r][p * a_col]);
#pragma GCC unroll 4
      for (int v = 0; v < V; ++v) one[r][v] = _mm512_fmadd_ps(w, x[v], one[r][v]);
    }
  }
#pragma GCC unroll 4
  for (int r = 0; r < R; ++r) {
#pragma GCC unroll 4
    for (int v = 0; v < V; ++v) {
      store(one[r][v], c[r] + v * kLanes, y[r] != nullptr ? y[r] + v * kLanes : nullptr, lanes[v],
            v, f);
    }
  }
}

template <int R, int V>
auto pick(Sum s0, Sum s1) {
  using Fn = void (*)(const float* const(&)[R], int64_t, const float*, int64_t, int64_t,
                      const __mmask16(&)[2], const __mmask16(&)[2], float* const(&)[R],
                      const float* const(&)[R], const Finish&);
  constexpr Sum kS = Sum::kSingle, kP = Sum::kSplit, kM = Sum::kMixed;
  static constexpr Fn table[3][3] = {{tile<R, V, kS, kS>, tile<R, V, kS, kP>, tile<R, V, kS, kM>},
                                     {tile<R, V, kP, kS>, tile<R, V, kP, kP>, tile<R, V, kP, kM>},
                                     {tile<R, V, kM, kS>, tile<R, V, kM, kP>, tile<R, V, kM, kM>}};
  return table[static_cast<int>(s0)][static_cast<int>(s1)];
}

// The pointers of a tile's R rows: A(i, 0 ..), C(i, j0 ..) and (kReluGrad) Y(i, j0 ..).
template <int R>
struct TileRows {
  const float* a[R];
  float* c[R];
  const float* y[R];
  TileRows(const int64_t* rows, const float* a0, int64_t a_row, float* c0, const float* y0,
           int64_t cols, int64_t j0) {
    for (int r = 0; r < R; ++r) {
      a[r] = a0 + rows[r] * a_row;
      c[r] = c0 + rows[r] * cols + j0;
      y[r] = y0 != nullptr ? y0 + rows[r] * cols + j0 : nullptr;
    }
  }
};

// R of a group's rows (rows[0 .. R)) by the columns j0 .. j0 + 32 of one block.
template <int R>
void run_tile(const int64_t* rows, const float* a, int64_t a_row, int64_t a_col, const float* b,
              int64_t ldb, int64_t length, float* c, const float* y, int64_t cols, int64_t j0,
              bool two, const __mmask16 (&lanes)[2], const __mmask16 (&split)[2], Sum s0, Sum s1,
              const Finish& f) {
  const TileRows<R> t(rows, a, a_row, c, y, cols, j0);
  (two ? pick<R, 2>(s0, s1) : pick<R, 1>(s0, s1))(t.a, a_col, b, ldb, length, lanes, split, t.c,
                                                  t.y, f);
}

template <int R>
void run_tile_single(const int64_t* rows, const float* a, int64_t a_row, int64_t a_col,
                     const float* b, int64_t ldb, int64_t length, float* c, const float* y,
                     int64_t cols, int64_t j0, const __mmask16 (&lanes)[4], const Finish& f) {
  const TileRows<R> t(rows, a, a_row, c, y, cols, j0);
  tile_single<R, 4>(t.a, a_col, b, ldb, length, lanes, t.c, t.y, f);
}

Sum sum_of(__mmask16 split, __mmask16 lanes) {
  if (split == 0) return Sum::kSingle;
  return split == lanes ? Sum::kSplit : Sum::kMixed;
}

// A result narrower than a vector (a layer's few Q-value columns), one chain per element: the
// lanes run along the rows instead. at[p * ld_at + i] = A(i, p); ct[j * rows + i] = C(i, j).
// Four 16-row vectors by J columns, one contraction block.
template <int J>
__attribute__((target("avx512f"))) void narrow_tile(const float* at, int64_t ld_at, const float* b,
                                                    int64_t ldb, int64_t length,
                                                    const __mmask16 (&lanes)[4], float* ct,
                                                    int64_t rows, const float* init, bool first) {
  __m512 acc[J][4];
#pragma GCC unroll 4
  for (int j = 0; j < J; ++j) {
#pragma GCC unroll 4
    for (int v = 0; v < 4; ++v) acc[j][v] = _mm512_setzero_ps();
  }
  for (int64_t p = 0; p < length; ++p) {
    __m512 x[4];
#pragma GCC unroll 4
    for (int v = 0; v < 4; ++v) x[v] = _mm512_maskz_loadu_ps(lanes[v], at + p * ld_at + v * kLanes);
#pragma GCC unroll 4
    for (int j = 0; j < J; ++j) {
      const __m512 y = _mm512_set1_ps(b[p * ldb + j]);
#pragma GCC unroll 4
      for (int v = 0; v < 4; ++v) acc[j][v] = _mm512_fmadd_ps(x[v], y, acc[j][v]);
    }
  }
#pragma GCC unroll 4
  for (int j = 0; j < J; ++j) {
    const __m512 base0 = _mm512_set1_ps(init != nullptr ? init[j] : 0.0F);
#pragma GCC unroll 4
    for (int v = 0; v < 4; ++v) {
      float* out = ct + j * rows + v * kLanes;
      const __m512 base = first ? base0 : _mm512_maskz_loadu_ps(lanes[v], out);
      _mm512_mask_storeu_ps(out, lanes[v], _mm512_add_ps(acc[j][v], base));
    }
  }
}

void narrow_gemm(const Plan& plan, int64_t depth, const float* at, int64_t ld_at, const float* b,
                 int64_t ldb, const float* bias, float* c) {
  const int64_t rows = plan.rows, cols = plan.cols;
  thread_local std::vector<float> ct;
  ct.resize(static_cast<std::size_t>(rows * cols));
  for (int64_t p0 = 0; p0 < depth;) {
    const int64_t length = next_block(depth - p0, kQ);
    for (int64_t i0 = 0; i0 < rows; i0 += 4 * kLanes) {
      const __mmask16 lanes[4] = {tail_lanes(rows - i0), tail_lanes(rows - i0 - kLanes),
                                  tail_lanes(rows - i0 - 2 * kLanes),
                                  tail_lanes(rows - i0 - 3 * kLanes)};
      for (int64_t j0 = 0; j0 < cols; j0 += 4) {
        const float* atp = at + p0 * ld_at + i0;
        const float* bp = b + p0 * ldb + j0;
        const float* init = bias != nullptr ? bias + j0 : nullptr;
        float* ctp = ct.data() + j0 * rows + i0;
        switch (std::min<int64_t>(4, cols - j0)) {
          case 4:
            narrow_tile<4>(atp, ld_at, bp, ldb, length, lanes, ctp, rows, init, p0 == 0);
            break;
          case 3:
            narrow_tile<3>(atp, ld_at, bp, ldb, length, lanes, ctp, rows, init, p0 == 0);
            break;
          case 2:
            narrow_tile<2>(atp, ld_at, bp, ldb, length, lanes, ctp, rows, init, p0 == 0);
            break;
          default:
            narrow_tile<1>(atp, ld_at, bp, ldb, length, lanes, ctp, rows, init, p0 == 0);
        }
      }
    }
    p0 += length;
  }
  for (int64_t i = 0; i < rows; ++i) {
    for (int64_t j = 0; j < cols; ++j) c[i * cols + j] = ct[j * rows + i];
  }
}

}  // namespace

void gemm(const Plan& plan, int64_t depth, const float* a, int64_t a_row, int64_t a_col,
          const float* b, int64_t ldb, const float* bias, float* c, Epilogue epilogue,
          const float* y) {
  const int64_t cols = plan.cols;
  if (plan.all_single && cols < kLanes && plan.rows >= kLanes && depth > 0 &&
      epilogue == Epilogue::kNone && (a_row == 1 || (a_col == 1 && a_row == depth))) {
    if (a_row == 1) {
      narrow_gemm(plan, depth, a, a_col, b, ldb, bias, c);
    } else {  // A row-major [rows, depth]: its transpose has the rows side by side
      thread_local std::vector<float> at;
      at.resize(static_cast<std::size_t>(plan.rows * depth));
      transpose(a, plan.rows, depth, at.data());
      narrow_gemm(plan, depth, at.data(), plan.rows, b, ldb, bias, c);
    }
    return;
  }
  if (depth == 0) {  // no block: C = init
    for (int64_t i = 0; i < plan.rows; ++i) {
      for (int64_t j = 0; j < cols; ++j) c[i * cols + j] = bias != nullptr ? bias[j] : 0.0F;
    }
    if (epilogue == Epilogue::kRelu) kernels::relu_inplace(c, plan.rows * cols);
    if (epilogue == Epilogue::kReluGrad) kernels::relu_backward_inplace(c, y, plan.rows * cols);
    return;
  }
  for (int64_t p0 = 0; p0 < depth;) {
    const int64_t length = next_block(depth - p0, kQ);
    const Finish finish{
        .init = nullptr, .first = p0 == 0, .last = p0 + length == depth, .epilogue = epilogue};
    for (std::size_t g = 0; g + 1 < plan.group_start.size(); ++g) {
      const int64_t* rows = plan.order.data() + plan.group_start[g];
      const int64_t n_rows = plan.group_start[g + 1] - plan.group_start[g];
      const uint16_t* masks = plan.masks.data() + g * plan.vectors;
      for (int64_t j0 = 0; j0 < cols;) {
        const int64_t v0 = j0 / kLanes;
        if (cols - j0 > 3 * kLanes && masks[v0] == 0 && masks[v0 + 1] == 0 && masks[v0 + 2] == 0 &&
            masks[v0 + 3] == 0) {  // 64 columns in one chain each
          const __mmask16 lanes[4] = {tail_lanes(cols - j0), tail_lanes(cols - j0 - kLanes),
                                      tail_lanes(cols - j0 - 2 * kLanes),
                                      tail_lanes(cols - j0 - 3 * kLanes)};
          Finish f = finish;
          if (bias != nullptr) f.init = bias + j0;
          const float* ap = a + p0 * a_col;
          const float* bp = b + p0 * ldb + j0;
          int64_t r = 0;
          for (; r + 4 <= n_rows; r += 4) {
            run_tile_single<4>(rows + r, ap, a_row, a_col, bp, ldb, length, c, y, cols, j0, lanes,
                               f);
          }
          switch (n_rows - r) {  // the rest in one tile: 4 to 12 chains, not 4 at a time
            case 3:
              run_tile_single<3>(rows + r, ap, a_row, a_col, bp, ldb, length, c, y, cols, j0, lanes,
                                 f);
              break;
            case 2:
              run_tile_single<2>(rows + r, ap, a_row, a_col, bp, ldb, length, c, y, cols, j0, lanes,
                                 f);
              break;
            case 1:
              run_tile_single<1>(rows + r, ap, a_row, a_col, bp, ldb, length, c, y, cols, j0, lanes,
                                 f);
              break;
            default:
              break;
          }
          j0 += 4 * kLanes;
          continue;
        }
        const bool two = cols - j0 > kLanes;
        const __mmask16 lanes[2] = {tail_lanes(cols - j0), tail_lanes(cols - j0 - kLanes)};
        const __mmask16 split[2] = {masks[v0], two ? masks[v0 + 1] : __mmask16{0}};
        const Sum s0 = sum_of(split[0], lanes[0]);
        const Sum s1 = two ? sum_of(split[1], lanes[1]) : Sum::kSingle;
        Finish f = finish;
        if (bias != nullptr) f.init = bias + j0;
        const float* ap = a + p0 * a_col;
        const float* bp = b + p0 * ldb + j0;
        int64_t r = 0;
        for (; r + 4 <= n_rows; r += 4) {
          run_tile<4>(rows + r, ap, a_row, a_col, bp, ldb, length, c, y, cols, j0, two, lanes,
                      split, s0, s1, f);
        }
        switch (n_rows - r) {
          case 3:
            run_tile<3>(rows + r, ap, a_row, a_col, bp, ldb, length, c, y, cols, j0, two, lanes,
                        split, s0, s1, f);
            break;
          case 2:
            run_tile<2>(rows + r, ap, a_row, a_col, bp, ldb, length, c, y, cols, j0, two, lanes,
                        split, s0, s1, f);
            break;
          case 1:
            run_tile<1>(rows + r, ap, a_row, a_col, bp, ldb, length, c, y, cols, j0, two, lanes,
                        split, s0, s1, f);
            break;
          default:
            break;
        }
        j0 += 2 * kLanes;
      }
    }
    p0 += length;
  }
}

namespace {

// The 8 x 8 block of x at (r0, c0) transposed into t (row strides ldx, ldt).
__attribute__((target("avx512f"))) void transpose8(const float* x, int64_t ldx, float* t,
                                                   int64_t ldt) {
  __m256 r[8], u[8];
#pragma GCC unroll 8
  for (int i = 0; i < 8; ++i) r[i] = _mm256_loadu_ps(x + i * ldx);
#pragma GCC unroll 4
  for (int i = 0; i < 8; i += 2) {  // interleave row pairs
    u[i] = _mm256_unpacklo_ps(r[i], r[i + 1]);
    u[i + 1] = _mm256_unpackhi_ps(r[i], r[i + 1]);
  }
#pragma GCC unroll 2
  for (int i = 0; i < 8; i += 4) {  // 2 x 2 blocks of pairs
    r[i] = _mm256_shuffle_ps(u[i], u[i + 2], _MM_SHUFFLE(1, 0, 1, 0));
    r[i + 1] = _mm256_shuffle_ps(u[i], u[i + 2], _MM_SHUFFLE(3, 2, 3, 2));
    r[i + 2] = _mm256_shuffle_ps(u[i + 1], u[i + 3], _MM_SHUFFLE(1, 0, 1, 0));
    r[i + 3] = _mm256_shuffle_ps(u[i + 1], u[i + 3], _MM_SHUFFLE(3, 2, 3, 2));
  }
#pragma GCC unroll 4
  for (int i = 0; i < 4; ++i) {  // the 128-bit halves
    _mm256_storeu_ps(t + i * ldt, _mm256_permute2f128_ps(r[i], r[i + 4], 0x20));
    _mm256_storeu_ps(t + (i + 4) * ldt, _mm256_permute2f128_ps(r[i], r[i + 4], 0x31));
  }
}

}  // namespace

void transpose(const float* x, int64_t rows, int64_t cols, float* t) {
  const int64_t rows8 = rows / 8 * 8, cols8 = cols / 8 * 8;
  for (int64_t r = 0; r < rows8; r += 8) {
    for (int64_t c = 0; c < cols8; c += 8)
      transpose8(x + r * cols + c, cols, t + c * rows + r, rows);
  }
  for (int64_t r = 0; r < rows; ++r) {
    for (int64_t c = r < rows8 ? cols8 : 0; c < cols; ++c) t[c * rows + r] = x[r * cols + c];
  }
}

void gemm_scalar(int64_t rows, int64_t cols, int64_t depth, const float* a, int64_t a_row,
                 int64_t a_col, const float* b, int64_t ldb, const float* bias, float* c) {
  const std::vector<uint8_t> split = split_map(rows, cols);
  for (int64_t i = 0; i < rows; ++i) {
    for (int64_t j = 0; j < cols; ++j) c[i * cols + j] = bias != nullptr ? bias[j] : 0.0F;
  }
  for (const auto& [p0, length] : depth_blocks(depth)) {
    const int64_t paired = length / 8 * 8;
    for (int64_t i = 0; i < rows; ++i) {
      for (int64_t j = 0; j < cols; ++j) {
        const bool two = split[i * cols + j] != 0;
        float even = 0.0F, odd = 0.0F;
        for (int64_t p = 0; p < length; ++p) {
          const float x = a[i * a_row + (p0 + p) * a_col], y = b[(p0 + p) * ldb + j];
          if (two && p < paired && p % 2 == 1) {
            odd = std::fma(x, y, odd);
          } else {
            even = std::fma(x, y, even);
          }
        }
        const float sum = two ? even + odd : even;
        c[i * cols + j] = sum + c[i * cols + j];
      }
    }
  }
}

}  // namespace chdqn::sgemm_haswell
