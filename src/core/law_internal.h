/*
 * law_internal.h — what the files of the snow law (rve.c, quadrature.c, law*.c) share
 * and nobody else needs.
 */
#ifndef AVANET_LAW_INTERNAL_H
#define AVANET_LAW_INTERNAL_H

/* M_PI is not in strict C11 / POSIX. */
#define AV_PI 3.14159265358979323846

#endif
