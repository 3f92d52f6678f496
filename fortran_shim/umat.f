C     ABAQUS/Standard UMAT for the breakage model (continuum breakage
C     mechanics). Compile with the job:  abaqus job=J user=umat.f
C     and link the breakage library built for the ABAQUS kit (see
C     fortran_shim/README.md). All the work is done in the library,
C     reached through ISO_C_BINDING; this file only forwards the call
C     and turns a fatal status into STDB_ABQERR + XIT.
C
C     PROPS (6): K, G, Ec, M, omega (degrees), theta.
C     STATEV (6, or 9 with the diagnostics): B, EVP, ESP, DB, DV, DQ,
C     DT, OPEN, NITER. Use *USER MATERIAL, CONSTANTS=6, UNSYMM.
C
      SUBROUTINE UMAT(STRESS,STATEV,DDSDDE,SSE,SPD,SCD,
     1 RPL,DDSDDT,DRPLDE,DRPLDT,
     2 STRAN,DSTRAN,TIME,DTIME,TEMP,DTEMP,PREDEF,DPRED,CMNAME,
     3 NDI,NSHR,NTENS,NSTATV,PROPS,NPROPS,COORDS,DROT,PNEWDT,
     4 CELENT,DFGRD0,DFGRD1,NOEL,NPT,LAYER,KSPT,JSTEP,KINC)
C
      INCLUDE 'ABA_PARAM.INC'
C
      CHARACTER*80 CMNAME
      DIMENSION STRESS(NTENS),STATEV(NSTATV),
     1 DDSDDE(NTENS,NTENS),DDSDDT(NTENS),DRPLDE(NTENS),
     2 STRAN(NTENS),DSTRAN(NTENS),TIME(2),PREDEF(1),DPRED(1),
     3 PROPS(NPROPS),COORDS(3),DROT(3,3),DFGRD0(3,3),DFGRD1(3,3),
     4 JSTEP(4)
C
      INTERFACE
        FUNCTION BKUMAT(STRESS,STATEV,DDSDDE,SSE,SPD,SCD,RPL,
     1   DDSDDT,DRPLDE,DRPLDT,STRAN,DSTRAN,TIME,DTIME,TEMP,DTEMP,
     2   PREDEF,DPRED,CMNAME,NDI,NSHR,NTENS,NSTATV,PROPS,NPROPS,
     3   COORDS,DROT,PNEWDT,CELENT,DFGRD0,DFGRD1,NOEL,NPT,LAYER,
     4   KSPT,JSTEP,KINC,MSG,MSGLEN)
     5   BIND(C, NAME='breakage_umat')
          USE ISO_C_BINDING
          IMPLICIT NONE
          INTEGER(C_INT) :: BKUMAT
          REAL(C_DOUBLE) :: STRESS(*),STATEV(*),DDSDDE(*),SSE,SPD,
     1     SCD,RPL,DDSDDT(*),DRPLDE(*),DRPLDT,STRAN(*),DSTRAN(*),
     2     TIME(*),DTIME,TEMP,DTEMP,PREDEF(*),DPRED(*),PROPS(*),
     3     COORDS(*),DROT(*),PNEWDT,CELENT,DFGRD0(*),DFGRD1(*)
          CHARACTER(KIND=C_CHAR) :: CMNAME(80), MSG(*)
          INTEGER(C_INT) :: NDI,NSHR,NTENS,NSTATV,NPROPS,NOEL,NPT,
     1     LAYER,KSPT,JSTEP(*),KINC
          INTEGER(C_INT), VALUE :: MSGLEN
        END FUNCTION BKUMAT
      END INTERFACE
C
      CHARACTER*256 MSG
      INTEGER ISTAT, INTV(1)
      DIMENSION REALV(1)
      CHARACTER*8 CHARV(1)
C
      ISTAT = BKUMAT(STRESS,STATEV,DDSDDE,SSE,SPD,SCD,RPL,DDSDDT,
     1 DRPLDE,DRPLDT,STRAN,DSTRAN,TIME,DTIME,TEMP,DTEMP,PREDEF,DPRED,
     2 CMNAME,NDI,NSHR,NTENS,NSTATV,PROPS,NPROPS,COORDS,DROT,PNEWDT,
     3 CELENT,DFGRD0,DFGRD1,NOEL,NPT,LAYER,KSPT,JSTEP,KINC,
     4 MSG,LEN(MSG))
C     0: done. 1: the library lowered PNEWDT (ABAQUS retries with a
C     smaller increment). 2: fatal input. 3: internal error, PNEWDT
C     lowered.
      IF (ISTAT .EQ. 2) THEN
        CALL BKFMSU(MSG)
        INTV(1) = NOEL
        REALV(1) = 0.0D0
        CHARV(1) = ' '
        CALL STDB_ABQERR(-2, MSG, INTV, REALV, CHARV)
        CALL XIT
      ELSE IF (ISTAT .EQ. 3) THEN
        CALL BKFMSU(MSG)
        INTV(1) = NOEL
        REALV(1) = 0.0D0
        CHARV(1) = ' '
        CALL STDB_ABQERR(-1, MSG, INTV, REALV, CHARV)
      END IF
      RETURN
      END
C
C     The library's message is NUL-terminated: blank from the NUL on,
C     and blank any '%' (STDB_ABQERR reads %I, %R, %S as fields).
      SUBROUTINE BKFMSU(MSG)
      CHARACTER*(*) MSG
      INTEGER I
      LOGICAL DONE
      DONE = .FALSE.
      DO 10 I = 1, LEN(MSG)
        IF (MSG(I:I) .EQ. CHAR(0)) DONE = .TRUE.
        IF (DONE .OR. MSG(I:I) .EQ. '%') MSG(I:I) = ' '
   10 CONTINUE
      RETURN
      END
