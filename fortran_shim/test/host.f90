! A Fortran host that calls the shims' UMAT and VUMAT as ABAQUS does. HOSTPREC.INC sets the
! real kind of the VUMAT arrays (4 or 8), as VABA_PARAM.INC does for the shim.
!
!   host umat        oedometric compression with shear through UMAT, one line per increment
!   host umat-bad    K < 0: the shim must report through STDB_ABQERR and stop with XIT
!   host vumat       a block of 7 points over 30 increments through VUMAT
!   host vumat-pack  the packaging call (stepTime = totalTime = 0)
!   host vumat-bad   a zero density: XPLB_ABQERR and XPLB_EXIT
program host
  implicit none
  include 'HOSTPREC.INC'
  character(len=32) :: mode
  call get_command_argument(1, mode)
  select case (trim(mode))
  case ('umat')
    call run_umat(.false.)
  case ('umat-bad')
    call run_umat(.true.)
  case ('vumat')
    call run_vumat(1.0_wp, 1590.0_wp)
  case ('vumat-pack')
    call run_vumat(0.0_wp, 1590.0_wp)
  case ('vumat-bad')
    call run_vumat(1.0_wp, 0.0_wp)
  case default
    stop 2
  end select

contains

  subroutine run_umat(bad)
    logical, intent(in) :: bad
    double precision :: stress(6), statev(9), ddsdde(6, 6), sse, spd, scd, rpl, ddsddt(6)
    double precision :: drplde(6), drpldt, stran(6), dstran(6), time(2), dtime, temp, dtemp
    double precision :: predef(1), dpred(1), props(6), coords(3), drot(3, 3), pnewdt, celent
    double precision :: dfgrd0(3, 3), dfgrd1(3, 3)
    integer :: ndi, nshr, ntens, nstatv, nprops, noel, npt, layer, kspt, jstep(4), kinc, k
    character(len=80) :: cmname
    external :: umat
    props = [3.0d8, 2.0d8, 3.0d5, 1.3d0, 70.0d0, 0.871d0]
    if (bad) props(1) = -1.0d0
    stress = 0; statev = 0; ddsdde = 0; sse = 0; spd = 0; scd = 0; rpl = 0; ddsddt = 0
    drplde = 0; drpldt = 0; stran = 0; time = 0; dtime = 1; temp = 293; dtemp = 0
    predef = 0; dpred = 0; coords = 0; celent = 1d-3
    drot = reshape([1d0, 0d0, 0d0, 0d0, 1d0, 0d0, 0d0, 0d0, 1d0], [3, 3])
    dfgrd0 = drot; dfgrd1 = drot
    ndi = 3; nshr = 3; ntens = 6; nstatv = 9; nprops = 6; noel = 7; npt = 3; layer = 1
    kspt = 1; jstep = [1, 1, 0, 0]; cmname = 'BREAKAGE'
    do k = 1, 80
      dstran = [-1.0d-3, 0d0, 0d0, 2.0d-4, -1.0d-4, 0.5d-4]
      pnewdt = 1d36
      kinc = k
      call umat(stress, statev, ddsdde, sse, spd, scd, rpl, ddsddt, drplde, drpldt, stran, &
                dstran, time, dtime, temp, dtemp, predef, dpred, cmname, ndi, nshr, ntens, &
                nstatv, props, nprops, coords, drot, pnewdt, celent, dfgrd0, dfgrd1, noel, &
                npt, layer, kspt, jstep, kinc)
      if (pnewdt < 1d0) stop 4
      stran = stran + dstran
      write (*, '(i0,999(1x,es25.17e3))') k - 1, stress, statev, ddsdde, sse, spd
    end do
  end subroutine run_umat

  subroutine run_vumat(t, rho)
    real(wp), intent(in) :: t, rho
    integer, parameter :: nb = 7, nc = 6, ns = 9
    integer :: nblock, ndir, nshr, nstatev, nfieldv, nprops, lanneal, i, c, k, nsteps
    real(wp) :: steptime, totaltime, dt, props(6), density(nb), coordmp(nb, 3), charlength(nb)
    real(wp) :: straininc(nb, nc), relspininc(nb, 3), tempold(nb), stretchold(nb, nc)
    real(wp) :: defgradold(nb, 9), fieldold(nb, 1), stressold(nb, nc), stateold(nb, ns)
    real(wp) :: enerinternold(nb), enerinelasold(nb), tempnew(nb), stretchnew(nb, nc)
    real(wp) :: defgradnew(nb, 9), fieldnew(nb, 1), stressnew(nb, nc), statenew(nb, ns)
    real(wp) :: enerinternnew(nb), enerinelasnew(nb)
    character(len=80) :: cmname
    external :: vumat
    nblock = nb; ndir = 3; nshr = 3; nstatev = ns; nfieldv = 1; nprops = 6; lanneal = 0
    steptime = t; totaltime = t; dt = 1e-7_wp; cmname = 'SAND'
    props = [3.0e8_wp, 2.0e8_wp, 3.0e5_wp, 1.3_wp, 70.0_wp, 0.871_wp]
    density = rho; coordmp = 0; charlength = 1e-3_wp; relspininc = 0; tempold = 293
    stretchold = 0; defgradold = 0; fieldold = 0; stressold = 0; stateold = 0
    enerinternold = 0; enerinelasold = 0; tempnew = 293; stretchnew = 0; defgradnew = 0
    fieldnew = 0
    nsteps = 30
    if (t == 0) nsteps = 1
    do k = 1, nsteps
      do c = 1, nc
        do i = 1, nb
          straininc(i, c) = increment(i, c)
        end do
      end do
      call vumat(nblock, ndir, nshr, nstatev, nfieldv, nprops, lanneal, steptime, totaltime, &
                 dt, cmname, coordmp, charlength, props, density, straininc, relspininc, &
                 tempold, stretchold, defgradold, fieldold, stressold, stateold, &
                 enerinternold, enerinelasold, tempnew, stretchnew, defgradnew, fieldnew, &
                 stressnew, statenew, enerinternnew, enerinelasnew)
      stressold = stressnew; stateold = statenew
      enerinternold = enerinternnew; enerinelasold = enerinelasnew
    end do
    do i = 1, nb
      write (*, '(i0,999(1x,es25.17e3))') i - 1, (real(stressnew(i, c), 8), c = 1, nc), &
        (real(statenew(i, c), 8), c = 1, ns), real(enerinternnew(i), 8), real(enerinelasnew(i), 8)
    end do
  end subroutine run_vumat

  ! Tensor strain increment of point i, component c (ABAQUS/Explicit order), exact in binary.
  real(wp) function increment(i, c)
    integer, intent(in) :: i, c
    if (c <= 3) then
      increment = -(1.0_wp + real(mod(i * 7 + c * 3, 11), wp) / 16.0_wp) / 512.0_wp
    else
      increment = (real(mod(i * 5 + c, 9), wp) - 4.0_wp) / 16384.0_wp
    end if
  end function increment
end program host
