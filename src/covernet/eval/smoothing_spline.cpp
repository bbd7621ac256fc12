#include "covernet/eval/detail/smoothing_spline.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

// The FITPACK routines below keep their Fortran names, 1-based indices and control flow
// (including goto) so that they can be read against parcur.f, fppara.f, fpbspl.f,
// fpgivs.f, fprota.f, fpback.f, fpdisc.f, fpknot.f, fprati.f and splev.f line by line.

namespace covernet::eval {

namespace {

// A Fortran array a(lead, cols), column-major, 1-based.
class FMat {
 public:
  FMat(int lead, int cols) : lead_(lead), v_(static_cast<std::size_t>(lead) * cols, 0.0) {}
  double& operator()(int i, int j) { return v_[static_cast<std::size_t>((j - 1) * lead_ + (i - 1))]; }

 private:
  int lead_;
  std::vector<double> v_;
};

// A Fortran vector, 1-based: p[1] .. p[n] (p[0] unused); a Fortran subarray z(j1) is
// passed as z + (j1 - 1).
using FVec = double*;

// Fortran REAL (single-precision) literals assigned to REAL*8 variables.
const double kCon1 = static_cast<double>(0.1f);
const double kCon9 = static_cast<double>(0.9f);
const double kCon4 = static_cast<double>(0.4e-01f);
const double kTol = static_cast<double>(0.1e-02f);
constexpr double kOne = 1.0, kHalf = 0.5;

void fpbspl(const FVec t, int /*n*/, int k, double x, int l, double* h /* h[1..20] */) {
  double hh[20];
  h[1] = kOne;
  for (int j = 1; j <= k; ++j) {
    for (int i = 1; i <= j; ++i) hh[i] = h[i];
    h[1] = 0.0;
    for (int i = 1; i <= j; ++i) {
      const int li = l + i, lj = li - j;
      if (t[li] == t[lj]) {
        h[i + 1] = 0.0;
        continue;
      }
      const double f = hh[i] / (t[li] - t[lj]);
      h[i] = h[i] + f * (t[li] - x);
      h[i + 1] = f * (x - t[lj]);
    }
  }
}

void fpgivs(double piv, double& ww, double& cos, double& sin) {
  const double store = std::abs(piv);
  double dd = 0.0;
  if (store >= ww) dd = store * std::sqrt(kOne + (ww / piv) * (ww / piv));
  if (store < ww) dd = ww * std::sqrt(kOne + (piv / ww) * (piv / ww));
  cos = ww / dd;
  sin = piv / dd;
  ww = dd;
}

void fprota(double cos, double sin, double& a, double& b) {
  const double stor1 = a, stor2 = b;
  b = cos * stor2 + sin * stor1;
  a = cos * stor1 - sin * stor2;
}

// Solves a * c = z, a upper triangular n x n of bandwidth k stored as a(nest, k).
// z and c may be the same array (fppara calls it so).
void fpback(FMat& a, const FVec z, int n, int k, FVec c) {
  const int k1 = k - 1;
  c[n] = z[n] / a(n, 1);
  int i = n - 1;
  if (i == 0) return;
  for (int j = 2; j <= n; ++j) {
    double store = z[i];
    int i1 = k1;
    if (j <= k1) i1 = j - 1;
    int m = i;
    for (int l = 1; l <= i1; ++l) {
      m = m + 1;
      store = store - c[m] * a(i, l + 1);
    }
    c[i] = store / a(i, 1);
    i = i - 1;
  }
}

void fpdisc(const FVec t, int n, int k2, FMat& b) {
  double h[13];
  const int k1 = k2 - 1, k = k1 - 1, nk1 = n - k1, nrint = nk1 - k;
  const double an = nrint;
  const double fac = an / (t[nk1 + 1] - t[k1]);
  for (int l = k2; l <= nk1; ++l) {
    const int lmk = l - k1;
    for (int j = 1; j <= k1; ++j) {
      const int ik = j + k1, lj = l + j, lk = lj - k2;
      h[j] = t[l] - t[lk];
      h[ik] = t[l] - t[lj];
    }
    int lp = lmk;
    for (int j = 1; j <= k2; ++j) {
      int jk = j;
      double prod = h[j];
      for (int i = 1; i <= k; ++i) {
        jk = jk + 1;
        prod = prod * h[jk] * fac;
      }
      const int lk = lp + k1;
      b(lmk, j) = (t[lk] - t[lp]) / prod;
      lp = lp + 1;
    }
  }
}

void fpknot(const FVec x, int /*m*/, FVec t, int& n, FVec fpint, int* nrdata, int& nrint, int istart) {
  const int k = (n - nrint - 1) / 2;
  double fpmax = 0.0;
  int jbegin = istart, number = 0, maxpt = 0, maxbeg = 0;
  for (int j = 1; j <= nrint; ++j) {
    const int jpoint = nrdata[j];
    if (!(fpmax >= fpint[j] || jpoint == 0)) {
      fpmax = fpint[j];
      number = j;
      maxpt = jpoint;
      maxbeg = jbegin;
    }
    jbegin = jbegin + jpoint + 1;
  }
  const int ihalf = maxpt / 2 + 1;
  const int nrx = maxbeg + ihalf;
  const int next = number + 1;
  if (next <= nrint) {
    for (int j = next; j <= nrint; ++j) {
      const int jj = next + nrint - j;
      fpint[jj + 1] = fpint[jj];
      nrdata[jj + 1] = nrdata[jj];
      const int jk = jj + k;
      t[jk + 1] = t[jk];
    }
  }
  nrdata[number] = ihalf - 1;
  nrdata[next] = maxpt - ihalf;
  const double am = maxpt;
  double an = nrdata[number];
  fpint[number] = fpmax * an / am;
  an = nrdata[next];
  fpint[next] = fpmax * an / am;
  const int jk = next + k;
  t[jk] = x[nrx];
  n = n + 1;
  nrint = nrint + 1;
}

double fprati(double& p1, double& f1, double p2, double f2, double& p3, double& f3) {
  double p;
  if (p3 > 0.0) {
    const double h1 = f1 * (f2 - f3), h2 = f2 * (f3 - f1), h3 = f3 * (f1 - f2);
    p = -(p1 * p2 * h3 + p2 * p3 * h1 + p3 * p1 * h2) / (p1 * h1 + p2 * h2 + p3 * h3);
  } else {
    p = (p1 * (f1 - f3) * f2 - p2 * (f2 - f3) * f1) / ((f1 - f2) * f3);
  }
  if (f2 < 0.0) {
    p3 = p2;
    f3 = f2;
  } else {
    p1 = p2;
    f1 = f2;
  }
  return p;
}

// fppara with iopt = 0 (the only mode splprep's first call uses).
void fppara(int idim, int m, const FVec u, const FVec x, const FVec w, double ub, double ue, int k,
            double s, int nest, double tol, int maxit, int k1, int k2, int& n, FVec t, FVec c,
            double& fp, FVec fpint, FVec z, FMat& a, FMat& b, FMat& g, FMat& q, int* nrdata, int& ier) {
  double acc = 0, cos = 0, fac = 0, fpart = 0, fpms = 0, fpold = 0, fp0 = 0, f1 = 0, f2 = 0, f3 = 0;
  double p = 0, pinv = 0, piv = 0, p1 = 0, p2 = 0, p3 = 0, rn = 0, sin = 0, store = 0, term = 0;
  double ui = 0, wi = 0;
  int i = 0, ich1 = 0, ich3 = 0, iter = 0, i1 = 0, i2 = 0, i3 = 0, j = 0, jj = 0, j1 = 0, k3 = 0;
  int l = 0, l0 = 0, mk1 = 0, newk = 0, nk1 = 0, nmax = 0, nmin = 0, nplus = 0, npl1 = 0, nrint = 0, n8 = 0;
  double h[21] = {};
  double xi[11] = {};
  const int nc = nest * idim;

  nmin = 2 * k1;
  acc = tol * s;
  nmax = m + k1;
  if (s > 0.0) goto L45;
  n = nmax;
  if (nmax > nest) goto L420;
L10:
  mk1 = m - k1;
  if (mk1 == 0) goto L60;
  k3 = k / 2;
  i = k2;
  j = k3 + 2;
  if (k3 * 2 == k) goto L30;
  for (l = 1; l <= mk1; ++l) {
    t[i] = u[j];
    i = i + 1;
    j = j + 1;
  }
  goto L60;
L30:
  for (l = 1; l <= mk1; ++l) {
    t[i] = (u[j] + u[j - 1]) * kHalf;
    i = i + 1;
    j = j + 1;
  }
  goto L60;
L45:
  // iopt = 0
  n = nmin;
  fpold = 0.0;
  nplus = 0;
  nrdata[1] = m - 2;
L60:
  iter = 1;
L60_top:
  if (iter > m) goto L250;
  {
    if (n == nmin) ier = -2;
    nrint = n - nmin + 1;
    nk1 = n - k1;
    i = n;
    for (j = 1; j <= k1; ++j) {
      t[j] = ub;
      t[i] = ue;
      i = i - 1;
    }
    fp = 0.0;
    for (i = 1; i <= nc; ++i) z[i] = 0.0;
    for (i = 1; i <= nk1; ++i)
      for (j = 1; j <= k1; ++j) a(i, j) = 0.0;
    l = k1;
    jj = 0;
    for (int it = 1; it <= m; ++it) {
      ui = u[it];
      wi = w[it];
      for (j = 1; j <= idim; ++j) {
        jj = jj + 1;
        xi[j] = x[jj] * wi;
      }
      while (!(ui < t[l + 1] || l == nk1)) l = l + 1;
      fpbspl(t, n, k, ui, l, h);
      for (i = 1; i <= k1; ++i) {
        q(it, i) = h[i];
        h[i] = h[i] * wi;
      }
      j = l - k1;
      for (i = 1; i <= k1; ++i) {
        j = j + 1;
        piv = h[i];
        if (piv == 0.0) continue;
        fpgivs(piv, a(j, 1), cos, sin);
        j1 = j;
        for (int j2 = 1; j2 <= idim; ++j2) {
          fprota(cos, sin, xi[j2], z[j1]);
          j1 = j1 + n;
        }
        if (i == k1) break;
        i2 = 1;
        i3 = i + 1;
        for (i1 = i3; i1 <= k1; ++i1) {
          i2 = i2 + 1;
          fprota(cos, sin, h[i1], a(j, i2));
        }
      }
      for (int j2 = 1; j2 <= idim; ++j2) fp = fp + xi[j2] * xi[j2];
    }
    if (ier == -2) fp0 = fp;
    fpint[n] = fp0;
    fpint[n - 1] = fpold;
    nrdata[n] = nplus;
    j1 = 1;
    for (int j2 = 1; j2 <= idim; ++j2) {
      fpback(a, z + (j1 - 1), nk1, k1, c + (j1 - 1));
      j1 = j1 + n;
    }
    fpms = fp - s;
    if (std::abs(fpms) < acc) goto L440;
    if (fpms < 0.0) goto L250;
    if (n == nmax) goto L430;
    if (n == nest) goto L420;
    if (ier == 0) goto L140;
    nplus = 1;
    ier = 0;
    goto L150;
  L140:
    npl1 = nplus * 2;
    rn = nplus;
    if (fpold - fp > acc) npl1 = static_cast<int>(rn * fpms / (fpold - fp));
    nplus = std::min(nplus * 2, std::max({npl1, nplus / 2, 1}));
  L150:
    fpold = fp;
    fpart = 0.0;
    i = 1;
    l = k2;
    newk = 0;
    jj = 0;
    for (int it = 1; it <= m; ++it) {
      if (!(u[it] < t[l] || l > nk1)) {
        newk = 1;
        l = l + 1;
      }
      term = 0.0;
      l0 = l - k2;
      for (int j2 = 1; j2 <= idim; ++j2) {
        fac = 0.0;
        j1 = l0;
        for (j = 1; j <= k1; ++j) {
          j1 = j1 + 1;
          fac = fac + c[j1] * q(it, j);
        }
        jj = jj + 1;
        const double r = w[it] * (fac - x[jj]);
        term = term + r * r;
        l0 = l0 + n;
      }
      fpart = fpart + term;
      if (newk == 0) continue;
      store = term * kHalf;
      fpint[i] = fpart - store;
      i = i + 1;
      fpart = store;
      newk = 0;
    }
    fpint[nrint] = fpart;
    for (l = 1; l <= nplus; ++l) {
      fpknot(u, m, t, n, fpint, nrdata, nrint, 1);
      if (n == nmax) goto L10;
      if (n == nest) goto L200;
    }
  }
L200:
  iter = iter + 1;
  goto L60_top;
L250:
  if (ier == -2) goto L440;
  fpdisc(t, n, k2, b);
  p1 = 0.0;
  f1 = fp0 - s;
  p3 = -kOne;
  f3 = fpms;
  p = 0.0;
  for (i = 1; i <= nk1; ++i) p = p + a(i, 1);
  rn = nk1;
  p = rn / p;
  ich1 = 0;
  ich3 = 0;
  n8 = n - nmin;
  for (iter = 1; iter <= maxit; ++iter) {
    pinv = kOne / p;
    for (i = 1; i <= nc; ++i) c[i] = z[i];
    for (i = 1; i <= nk1; ++i) {
      g(i, k2) = 0.0;
      for (j = 1; j <= k1; ++j) g(i, j) = a(i, j);
    }
    for (int it = 1; it <= n8; ++it) {
      for (i = 1; i <= k2; ++i) h[i] = b(it, i) * pinv;
      for (j = 1; j <= idim; ++j) xi[j] = 0.0;
      for (j = it; j <= nk1; ++j) {
        piv = h[1];
        fpgivs(piv, g(j, 1), cos, sin);
        j1 = j;
        for (int j2 = 1; j2 <= idim; ++j2) {
          fprota(cos, sin, xi[j2], c[j1]);
          j1 = j1 + n;
        }
        if (j == nk1) break;
        i2 = k1;
        if (j > n8) i2 = nk1 - j;
        for (i = 1; i <= i2; ++i) {
          i1 = i + 1;
          fprota(cos, sin, h[i1], g(j, i1));
          h[i] = h[i1];
        }
        h[i2 + 1] = 0.0;
      }
    }
    j1 = 1;
    for (int j2 = 1; j2 <= idim; ++j2) {
      fpback(g, c + (j1 - 1), nk1, k2, c + (j1 - 1));
      j1 = j1 + n;
    }
    fp = 0.0;
    l = k2;
    jj = 0;
    for (int it = 1; it <= m; ++it) {
      if (!(u[it] < t[l] || l > nk1)) l = l + 1;
      l0 = l - k2;
      term = 0.0;
      for (int j2 = 1; j2 <= idim; ++j2) {
        fac = 0.0;
        j1 = l0;
        for (j = 1; j <= k1; ++j) {
          j1 = j1 + 1;
          fac = fac + c[j1] * q(it, j);
        }
        jj = jj + 1;
        term = term + (fac - x[jj]) * (fac - x[jj]);
        l0 = l0 + n;
      }
      fp = fp + term * (w[it] * w[it]);
    }
    fpms = fp - s;
    if (std::abs(fpms) < acc) goto L440;
    if (iter == maxit) goto L400;
    p2 = p;
    f2 = fpms;
    if (ich3 != 0) goto L340;
    if ((f2 - f3) > acc) goto L335;
    p3 = p2;
    f3 = f2;
    p = p * kCon4;
    if (p <= p1) p = p1 * kCon9 + p2 * kCon1;
    continue;
  L335:
    if (f2 < 0.0) ich3 = 1;
  L340:
    if (ich1 != 0) goto L350;
    if ((f1 - f2) > acc) goto L345;
    p1 = p2;
    f1 = f2;
    p = p / kCon4;
    if (p3 < 0.0) continue;
    if (p >= p3) p = p2 * kCon1 + p3 * kCon9;
    continue;
  L345:
    if (f2 > 0.0) ich1 = 1;
  L350:
    if (f2 >= f1 || f2 <= f3) goto L410;
    p = fprati(p1, f1, p2, f2, p3, f3);
  }
L400:
  ier = 3;
  goto L440;
L410:
  ier = 2;
  goto L440;
L420:
  ier = 1;
  goto L440;
L430:
  ier = -1;
L440:
  return;
}

}  // namespace

ParametricSpline fit_parametric_spline(const std::vector<geometry::Vec2>& points, int k, double s) {
  const int m = static_cast<int>(points.size());
  const int idim = 2;
  if (k < 1 || k > 5) throw std::invalid_argument("spline degree must be in 1..5");
  if (m <= k) throw std::invalid_argument("a spline of degree k needs more than k points");
  if (!(s >= 0.0)) throw std::invalid_argument("smoothing must be >= 0");
  // splprep: nest = m + 2k (s > 0), at least 2k + 3; s == 0 -> m + k + 1.
  int nest = m + 2 * k;
  if (s == 0.0) nest = m + k + 1;
  nest = std::max(nest, 2 * k + 3);
  const int k1 = k + 1, k2 = k1 + 1;

  // 1-based storage (index 0 unused).
  std::vector<double> u(m + 1, 0.0), x(2 * m + 1, 0.0), w(m + 1, 1.0);
  for (int i = 0; i < m; ++i) {
    x[2 * i + 1] = points[i].x;
    x[2 * i + 2] = points[i].y;
  }
  // parcur, ipar = 0: cumulative chord length normalised to [0, 1].
  {
    int i1 = 0, i2 = idim;
    u[1] = 0.0;
    for (int i = 2; i <= m; ++i) {
      double dist = 0.0;
      for (int j = 1; j <= idim; ++j) {
        i1 = i1 + 1;
        i2 = i2 + 1;
        dist = dist + (x[i2] - x[i1]) * (x[i2] - x[i1]);
      }
      u[i] = u[i - 1] + std::sqrt(dist);
    }
    if (u[m] <= 0.0) throw std::invalid_argument("spline points all coincide");
    for (int i = 2; i <= m; ++i) u[i] = u[i] / u[m];
    u[m] = 1.0;
    for (int i = 2; i <= m; ++i) {
      if (u[i - 1] >= u[i]) throw std::invalid_argument("consecutive spline points coincide");
    }
  }
  const int nc = nest * idim;
  std::vector<double> t(nest + 1, 0.0), c(nc + 1, 0.0), fpint(nest + 1, 0.0), z(nc + 1, 0.0);
  std::vector<int> nrdata(nest + 1, 0);
  FMat a(nest, k1), b(nest, k2), g(nest, k2), q(m, k1);
  int n = 0, ier = 0;
  double fp = 0.0;
  fppara(idim, m, u.data(), x.data(), w.data(), 0.0, 1.0, k, s, nest, kTol, 20, k1, k2, n, t.data(),
         c.data(), fp, fpint.data(), z.data(), a, b, g, q, nrdata.data(), ier);

  ParametricSpline out;
  out.degree = k;
  out.residual = fp;
  out.ier = ier;
  if (ier > 0 && n == 0) n = 1;
  out.knots.assign(t.begin() + 1, t.begin() + 1 + n);
  const int nk1 = n - k - 1;
  // Coefficients of coordinate j start at c(1 + j * n) (stride n, not nest).
  out.coeff_x.assign(c.begin() + 1, c.begin() + 1 + nk1);
  out.coeff_y.assign(c.begin() + 1 + n, c.begin() + 1 + n + nk1);
  return out;
}

std::vector<geometry::Vec2> evaluate_spline(const ParametricSpline& sp, const std::vector<double>& params) {
  const int k = sp.degree, n = static_cast<int>(sp.knots.size());
  const int k1 = k + 1, k2 = k1 + 1, nk1 = n - k1;
  std::vector<double> t(n + 1, 0.0);
  std::copy(sp.knots.begin(), sp.knots.end(), t.begin() + 1);
  std::vector<geometry::Vec2> out;
  out.reserve(params.size());
  double h[21] = {};
  // splev.f per coordinate; both share the knot search, so evaluate them together.
  int l = k1, l1 = l + 1;
  for (double arg : params) {
    while (!(arg >= t[l] || l1 == k2)) {
      l1 = l;
      l = l - 1;
    }
    while (!(arg < t[l1] || l == nk1)) {
      l = l1;
      l1 = l + 1;
    }
    fpbspl(t.data(), n, k, arg, l, h);
    double spx = 0.0, spy = 0.0;
    int ll = l - k1;
    for (int j = 1; j <= k1; ++j) {
      ll = ll + 1;
      spx = spx + sp.coeff_x[ll - 1] * h[j];
      spy = spy + sp.coeff_y[ll - 1] * h[j];
    }
    out.push_back({spx, spy});
  }
  return out;
}

std::vector<double> linspace01(std::size_t count) {
  std::vector<double> out(count);
  if (count == 0) return out;
  if (count == 1) {
    out[0] = 0.0;
    return out;
  }
  const double step = 1.0 / static_cast<double>(count - 1);
  for (std::size_t i = 0; i < count; ++i) out[i] = static_cast<double>(i) * step + 0.0;
  out.back() = 1.0;
  return out;
}

}  // namespace covernet::eval
