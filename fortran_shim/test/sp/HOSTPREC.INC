integer, parameter :: wp = 4
