! Plane-shear layer with vertical gravity through the segflux Fortran module:
! the same profile as examples/embed/c (see its header comment for the
! physics), evaluated in one batch call. Checks:
!   1. F_seg and w against eq. (3.3) with the paper's F(mu) at R = 4 and the
!      provisional C_d = 3 pi, to 1e-6 relative;
!   2. the batch call and one-point calls agree exactly;
!   3. w > 0 everywhere: large grains rise (GFP 2016, vertical gravity);
!   4. R = 2 is refused with SEGFLUX_ERR_OUT_OF_RANGE and a message listing 1, 4.
program segflux_embed_fortran
  use, intrinsic :: iso_c_binding
  use segflux
  implicit none
  integer, parameter :: n = 21
  real(c_double), parameter :: pi = 3.14159265358979323846d0
  real(c_double), parameter :: d = 1.5d-3, dc = 6d-3, rho = 2500d0, h = 0.06d0, P_h = 2000d0, &
       mu_h = 0.5d0, gz0 = -9.81d0, phi0 = 0.8d0
  real(c_double) :: z(n), mu(n), P(n), dPdz(n), gd(n), gz(n), F_seg(n), w(n), Dv(n), Iv(n)
  real(c_double) :: s1(n), s2(n), s3(n), Ii, phi, F, area, fseg, wr
  type(c_ptr) :: laws
  type(segflux_grain) :: grain, r2
  type(segflux_state) :: st
  type(segflux_result) :: res
  integer :: i, passed, bad
  integer(c_int) :: status
  logical :: ok

  grain = segflux_grain(d, dc, rho)
  ! the paper's law, so that the checks can use its published formulas
  ! (segflux_load_default gives the DEM-calibrated default)
  if (segflux_load_file('builtin:paper', laws) /= SEGFLUX_OK) then
     print '(a)', 'FAILED to load the paper law: ' // segflux_error_message()
     stop 1
  end if
  do i = 1, n
     z(i) = h * (i - 1) / (n - 1)
     P(i) = P_h + rho * phi0 * abs(gz0) * (h - z(i))
     dPdz(i) = rho * phi0 * gz0
     mu(i) = mu_h * P_h / P(i)
     if (segflux_rheology(laws, mu(i), Ii, phi) /= SEGFLUX_OK) stop 1
     gd(i) = Ii * sqrt(P(i) / rho) / d
     gz(i) = gz0
  end do
  status = segflux_eval_batch(laws, grain, mu, P, gd, F_seg, w, Dv, dPdz=dPdz, gz=gz, I=Iv, bad=bad)
  if (status /= SEGFLUX_OK) then
     print '(a,i0,a)', 'FAILED batch at point ', bad, ': ' // segflux_error_message()
     stop 1
  end if
  print '(a10,a9,a11,3a14)', 'z [m]', 'mu', 'I', 'F_seg [N]', 'w [m/s]', 'D [m2/s]'
  do i = 1, n
     print '(f10.4,f9.4,es11.4,3es14.6)', z(i), mu(i), Iv(i), F_seg(i), w(i), Dv(i)
  end do
  passed = 0

  ok = .true.
  area = pi * dc**2 / 4
  do i = 1, n
     F = 2.4d0 + 0.73d0 * exp(-(mu(i) - 0.28d0) / 0.051d0)
     fseg = -area * F * dPdz(i)
     wr = (fseg + rho * area * gz0) * gd(i) / (3 * pi * mu(i) * P(i))
     ok = ok .and. abs(F_seg(i) - fseg) <= 1d-6 * abs(fseg) .and. abs(w(i) - wr) <= 1d-6 * abs(wr)
  end do
  call report(1, 'eq. 3.3 and w against the formulas', ok)

  ok = .true.
  do i = 1, n
     st = segflux_state(mu(i), P(i), dPdz(i), 0d0, gd(i), gz0)
     ok = ok .and. segflux_evaluate(laws, grain, st, res) == SEGFLUX_OK
     ok = ok .and. res%F_seg == F_seg(i) .and. res%w == w(i) .and. res%D == Dv(i)
  end do
  call report(2, 'batch equals one-point calls', ok)

  call report(3, 'w > 0: large grains rise', all(w > 0))

  r2 = segflux_grain(d, 2 * d, rho)
  status = segflux_eval_batch(laws, r2, mu, P, gd, s1, s2, s3, dPdz=dPdz, gz=gz, bad=bad)
  ok = status == SEGFLUX_ERR_OUT_OF_RANGE .and. index(segflux_error_message(), '1, 4') > 0
  print '(a)', 'R = 2: ' // segflux_error_message()
  call report(4, 'R = 2 refused', ok)

  call segflux_free(laws)
  print '(a,i0,a)', 'segflux-embed-fortran: ', passed, ' of 4 checks passed'
  if (passed /= 4) stop 1

contains

  subroutine report(k, what, good)
    integer, intent(in) :: k
    character(len=*), intent(in) :: what
    logical, intent(in) :: good
    if (good) then
       print '(a,i0,a)', 'check ', k, ' (' // what // '): ok'
       passed = passed + 1
    else
       print '(a,i0,a)', 'check ', k, ' (' // what // '): FAILED'
    end if
  end subroutine report

end program segflux_embed_fortran
