/* Steps a scenario's controller through a recorded run: reads SCENARIO.toml and the run's
 * trajectory.csv (written by `strata run`), feeds each row's measurements and references to
 * strata_controller_step (then strata_controller_prepare while the plant runs) and compares the inputs and statuses with the recorded ones, bit for
 * bit. Exit status 0 when every sample matches.
 *
 *   cc -o replay examples/c/replay.c -Icrates/strata-c/include target/release/libstrata_c.a \
 *      -lpthread -ldl -lm
 *   ./replay scenarios/robot/nmpc_setpoint.toml out/trajectory.csv
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "strata.h"

#define MAX_LINE 65536
#define MAX_COLUMNS 256
#define MAX_SIGNALS 32

static char *read_file(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *text = malloc((size_t)size + 1);
    if (!text || fread(text, 1, (size_t)size, f) != (size_t)size) {
        fclose(f);
        free(text);
        return NULL;
    }
    fclose(f);
    text[size] = '\0';
    *len = (size_t)size;
    return text;
}

/* Splits `line` at commas in place; returns the number of cells. */
static size_t split(char *line, char **cells) {
    size_t n = 0;
    cells[n++] = line;
    for (char *p = line; *p && n < MAX_COLUMNS; p++) {
        if (*p == ',') {
            *p = '\0';
            cells[n++] = p + 1;
        } else if (*p == '\n' || *p == '\r') {
            *p = '\0';
        }
    }
    return n;
}

static long find(char **header, size_t n, const char *prefix, const char *name) {
    char wanted[256];
    snprintf(wanted, sizeof wanted, "%s.%s", prefix, name);
    for (size_t i = 0; i < n; i++)
        if (strcmp(header[i], wanted) == 0) return (long)i;
    return -1;
}

static double cell(const char *text) { return *text ? strtod(text, NULL) : (double)NAN; }

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s SCENARIO.toml TRAJECTORY.csv\n", argv[0]);
        return 2;
    }
    size_t len = 0;
    char *text = read_file(argv[1], &len);
    if (!text) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 2;
    }
    StrataError *error = NULL;
    StrataController *ctl = strata_controller_from_scenario(text, len, &error);
    free(text);
    if (!ctl) {
        fprintf(stderr, "%s: %s\n", argv[1], strata_error_message(error));
        strata_error_free(error);
        return 2;
    }
    size_t ny = 0, nu = 0, nd = 0;
    strata_controller_sizes(ctl, &ny, &nu, &nd);
    if (ny > MAX_SIGNALS || nu > MAX_SIGNALS) return 2;

    FILE *csv = fopen(argv[2], "r");
    static char line[MAX_LINE], header_line[MAX_LINE];
    char *header[MAX_COLUMNS], *cells[MAX_COLUMNS];
    if (!csv || !fgets(header_line, sizeof header_line, csv)) {
        fprintf(stderr, "cannot read %s\n", argv[2]);
        return 2;
    }
    size_t columns = split(header_line, header);
    long y_col[MAX_SIGNALS], ref_col[MAX_SIGNALS], u_col[MAX_SIGNALS], status_col = -1;
    char name[256];
    for (size_t i = 0; i < ny; i++) {
        strata_controller_output_name(ctl, i, name, sizeof name);
        y_col[i] = find(header, columns, "y", name);
        ref_col[i] = find(header, columns, "ref", name);
    }
    for (size_t i = 0; i < nu; i++) {
        strata_controller_input_name(ctl, i, name, sizeof name);
        u_col[i] = find(header, columns, "u", name);
    }
    for (size_t i = 0; i < columns; i++)
        if (strcmp(header[i], "status") == 0) status_col = (long)i;

    double y[MAX_SIGNALS], reference[MAX_SIGNALS], u[MAX_SIGNALS];
    long samples = 0, mismatches = 0;
    while (fgets(line, sizeof line, csv)) {
        size_t n = split(line, cells);
        if (n != columns) break;
        for (size_t i = 0; i < ny; i++) {
            y[i] = y_col[i] >= 0 ? cell(cells[y_col[i]]) : (double)NAN;
            reference[i] = ref_col[i] >= 0 ? cell(cells[ref_col[i]]) : (double)NAN;
        }
        StrataStatus status;
        int code = strata_controller_step(ctl, y, ny, reference, ny, NULL, 0, u, nu, &status);
        if (code != STRATA_OK) {
            fprintf(stderr, "sample %ld: %s\n", samples, strata_controller_last_error(ctl));
            strata_controller_free(ctl);
            return 1;
        }
        int same = status_col >= 0 && strcmp(strata_status_name(status), cells[status_col]) == 0;
        for (size_t i = 0; i < nu; i++) {
            double recorded = cell(cells[u_col[i]]);
            same = same && memcmp(&u[i], &recorded, sizeof(double)) == 0;
        }
        if (!same) {
            mismatches++;
            fprintf(stderr, "sample %ld differs: status %s\n", samples, strata_status_name(status));
        }
        /* While the plant applies u: prepare the next sample (a real-time iteration's
           preparation phase; nothing for other controllers). */
        if (strata_controller_prepare(ctl, NULL) != STRATA_OK) {
            fprintf(stderr, "sample %ld: %s\n", samples, strata_controller_last_error(ctl));
            strata_controller_free(ctl);
            return 1;
        }
        samples++;
    }
    fclose(csv);
    strata_controller_free(ctl);
    printf("%ld samples, %ld differ\n", samples, mismatches);
    return mismatches == 0 && samples > 0 ? 0 : 1;
}
