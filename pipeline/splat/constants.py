"""gsplat 1.5.3's rasteriser constants, shared by every backend: brute.py, reference.py, cpu.py and the C++
sources it compiles (which define their own copies; a test checks them against these)."""

EPS2D = 0.3  # added to every 2D covariance (gsplat's low-pass filter)
NEAR_PLANE = 0.01  # m: Gaussians nearer to the camera than this are culled
FOV_CLAMP = 0.3  # the Jacobian's view-space x/y is clamped this fraction of the half-width beyond the image
ALPHA_MIN = 1.0 / 255.0  # a Gaussian's alpha at a pixel below this is skipped
ALPHA_MAX = 0.999  # alpha is clipped to this
T_MIN = 1e-4  # a pixel stops before the Gaussian that would take its transmittance to this or below
TILE = 16  # pixels per tile edge (binning)
EXTEND = 3.33  # a Gaussian's screen radius is at most this many standard deviations
SH_C0 = 0.28209479177387814  # the degree-0 spherical harmonic: colour = SH_C0 * f_dc + 0.5
