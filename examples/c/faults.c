/*
 * A negative test of scripts/check_c.sh: each argument names one defect that the script's
 * checks must report (the script runs this program expecting failure, so that a sanitizer or
 * valgrind run that silently checks nothing cannot pass).
 *
 *   heap-read   reads one element past the end of a heap array (AddressSanitizer's
 *               heap-buffer-overflow; valgrind memcheck's "Invalid read")
 *   overflow    overflows a signed int (UndefinedBehaviorSanitizer's signed-integer-overflow)
 *   leak        loses the only pointer to a heap block (LeakSanitizer; memcheck's "definitely
 *               lost" with --leak-check=full)
 *
 * The values come from the command line so that the compiler cannot prove the defect away.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Allocates a block, reads it and drops the only pointer to it. */
__attribute__((noinline)) static int lose(size_t size) {
    char *volatile p = malloc(size);
    if (p == NULL) {
        exit(2);
    }
    memset(p, 1, size);
    int x = p[size / 2];
    p = NULL;
    return x;
}

/* Overwrites the stack below the caller's frame, where a copy of the lost pointer could remain
 * and hide the leak from a conservative scan. */
__attribute__((noinline)) static void scrub(void) {
    volatile char junk[16384];
    for (size_t i = 0; i < sizeof junk; i++) {
        junk[i] = 0;
    }
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: faults heap-read|overflow|leak\n");
        return 2;
    }
    int n = (int)strlen(argv[1]); /* 9, 8 or 4: not a compile-time constant */
    if (strcmp(argv[1], "heap-read") == 0) {
        int *a = malloc((size_t)n * sizeof *a);
        if (a == NULL) {
            return 2;
        }
        for (int i = 0; i < n; i++) {
            a[i] = i;
        }
        int past_the_end = a[n];
        free(a);
        printf("%d\n", past_the_end);
        return 0;
    }
    if (strcmp(argv[1], "overflow") == 0) {
        int big = 0x7ffffff0 + n;
        printf("%d\n", big + 0x7ffffff0);
        return 0;
    }
    if (strcmp(argv[1], "leak") == 0) {
        int x = lose((size_t)n * 1000);
        scrub();
        printf("%d\n", x);
        return 0;
    }
    fprintf(stderr, "faults: unknown defect `%s`\n", argv[1]);
    return 2;
}
