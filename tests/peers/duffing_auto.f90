! AUTO-07p equations for tests/continuation.rs: the forced oscillator
!   x'' + delta (1 - kappa x^2) x' + alpha x + beta x^3 = F cos(w t)
! (Duffing: kappa = 0; van der Pol: delta = -mu, kappa = 1), made autonomous with the attracting clock (c, s) -> (cos w t, sin w t) (AUTO's standard
! trick for periodic forcing). PAR(1) = w, PAR(2) = F, PAR(3) = delta, PAR(4) = alpha,
! PAR(5) = beta, PAR(6) = kappa, PAR(11) = the period. The start (STPNT) is the exact
! orbit at F = 0, at rest at x = X0. W0, DELTA, ALPHA, BETA, X0 and KAPPA are put in by the test.
SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)
  DOUBLE PRECISION x, v, c, s, w, r
  x = U(1); v = U(2); c = U(3); s = U(4)
  w = PAR(1)
  r = c*c + s*s
  F(1) = v
  F(2) = -PAR(3)*(1.0D0 - PAR(6)*x*x)*v - PAR(4)*x - PAR(5)*x**3 + PAR(2)*c
  F(3) = c - w*s - c*r
  F(4) = s + w*c - s*r
END SUBROUTINE FUNC

SUBROUTINE STPNT(NDIM,U,PAR,T)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
  DOUBLE PRECISION PI
  PI = 4.0D0*ATAN(1.0D0)
  PAR(1) = W0
  PAR(2) = 0.0D0
  PAR(3) = DELTA
  PAR(4) = ALPHA
  PAR(5) = BETA
  PAR(6) = KAPPA
  PAR(11) = 2.0D0*PI/PAR(1)
  U(1) = X0
  U(2) = 0.0D0
  U(3) = COS(2.0D0*PI*T)
  U(4) = SIN(2.0D0*PI*T)
END SUBROUTINE STPNT

SUBROUTINE BCND
END SUBROUTINE BCND
SUBROUTINE ICND
END SUBROUTINE ICND
SUBROUTINE FOPT
END SUBROUTINE FOPT
SUBROUTINE PVLS
END SUBROUTINE PVLS
