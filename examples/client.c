/* examples/client.c - a tiny C client of libripples: an SCA run of 1e6
 * iterations on 100 x 60, then its wavelength and checksum.  Build against an
 * installed tree with
 *   cc examples/client.c $(pkg-config --cflags --libs ripples) -o client
 * (docs/library.md). */
#include <ripples.h>
#include <stdio.h>
#include <string.h>

/* Prints the progress every call; never asks to stop. */
static int show(uint64_t t, uint64_t target, void *user)
{
    (void)user;
    fprintf(stderr, "\rt = %llu of %llu", (unsigned long long)t, (unsigned long long)target);
    return 0;
}

int main(void)
{
    char err[1024];
    ripples_sim *s = ripples_create_ini("model = sca\nW = 100\nH = 60\niters = 1e6\nseed = 7\n",
                                        err, sizeof err);
    if (!s) {
        fprintf(stderr, "client: %s\n", err);
        return 1;
    }
    if (ripples_advance(s, 1000000, show, NULL) != RIPPLES_OK) {
        fprintf(stderr, "\nclient: %s\n", ripples_error(s));
        ripples_free(s);
        return 1;
    }
    ripples_measures m;
    if (ripples_observe(s, -1, &m) == RIPPLES_OK)
        for (int i = 0; i < m.n; i++)
            if (strcmp(m.m[i].name, "wavelength") == 0)
                printf("\nwavelength      %.4g cells\n", m.m[i].value);
    printf("checksum        %016llx\n", (unsigned long long)ripples_checksum(s));
    ripples_free(s);
    return 0;
}
