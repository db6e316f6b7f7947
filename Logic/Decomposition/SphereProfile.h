#pragma once
// The image of one projected sphere in the line-integral domain: its chord length
// 2 sqrt(R^2 - rho^2) blurred by the focal spot and the detector (an isotropic Gaussian).
// Blurring a ball's projection with a 2D Gaussian equals projecting the ball convolved
// with a 3D Gaussian of the same sigma (the third axis integrates out), and that 3D
// convolution has a closed form, so the profile is one smooth 1D integral per radius:
// tabulated once, in units of the radius, and interpolated.
namespace mtfn {

/// Chord length (in units of R) at rho = t R of a sphere of radius R blurred by sigma =
/// kappa R: P(t; 0) = 2 sqrt(1 - t^2). The blurred projection of a sphere of radius R px
/// is then R P(rho / R; sigma / R) px of chord. kappa is clamped to [0, maxKappa()];
/// beyond 1 + 6 kappa the profile is 0. dt, dkappa (optional) receive the partial
/// derivatives (of the interpolant). Thread-safe; the table is built on first use (~20 ms).
double blurredSphereProfile(double t, double kappa, double* dt = nullptr, double* dkappa = nullptr);

/// Largest tabulated sigma / R (0.3: a 2 px blur on a sphere of 7 px radius).
double maxKappa();

/// The same profile by direct quadrature (no table): for tests and the table itself.
double blurredSphereProfileExact(double t, double kappa);

} // namespace mtfn
