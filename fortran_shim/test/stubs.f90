! Stand-ins for the ABAQUS utility routines the shims call: they print what ABAQUS would
! write to the message file, and the exits stop the process with status 3.
subroutine xit()
  print '(a)', 'XIT called'
  stop 3
end subroutine xit

subroutine stdb_abqerr(lop, string, intv, realv, charv)
  integer, intent(in) :: lop, intv(*)
  character(len=*), intent(in) :: string
  double precision, intent(in) :: realv(*)
  character(len=8), intent(in) :: charv(*)
  print '(a,i0,1x,a,1x,i0)', 'STDB_ABQERR ', lop, trim(string), intv(1)
  if (.false.) print *, realv(1), charv(1)
end subroutine stdb_abqerr

subroutine xplb_exit()
  print '(a)', 'XPLB_EXIT called'
  stop 3
end subroutine xplb_exit

subroutine xplb_abqerr(lop, string, intv, realv, charv)
  integer, intent(in) :: lop, intv(*)
  character(len=*), intent(in) :: string
  real, intent(in) :: realv(*)
  character(len=8), intent(in) :: charv(*)
  print '(a,i0,1x,a,1x,i0)', 'XPLB_ABQERR ', lop, trim(string), intv(1)
  if (.false.) print *, realv(1), charv(1)
end subroutine xplb_abqerr
