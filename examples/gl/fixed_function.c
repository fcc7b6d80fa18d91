/*
 * The bench scene in OpenGL's fixed-function pipeline, as someone comparing litmus with GL
 * would write it: OSMesa (Mesa's off-screen GL, on the same llvmpipe lavapipe uses),
 * glLight/glMaterial, the same 25,000-triangle sphere (101 stacks, 125 slices, analytic
 * normals) and lights as litmus's `bench_scene` (src/bench/mod.rs), per-vertex lighting with a
 * local viewer, the mesh in buffer objects drawn with glDrawElements, glReadPixels after every
 * frame.
 *
 *   cc -O2 -o fixed_function fixed_function.c -lOSMesa -lm     (Debian: libosmesa6-dev)
 *   ./fixed_function WIDTH HEIGHT FRAMES [OUT.ppm]
 *
 * Prints one JSON line: the context and geometry's setup, the first frame, and each steady
 * frame (draw + glReadPixels) in milliseconds; OUT.ppm gets the last frame (top row first).
 * `litmus bench --gl` compiles and runs it beside its own frames.
 */
#define GL_GLEXT_PROTOTYPES
#include <GL/osmesa.h>
#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: %s WIDTH HEIGHT FRAMES [OUT.ppm]\n", argv[0]);
        return 2;
    }
    int w = atoi(argv[1]), h = atoi(argv[2]), frames = atoi(argv[3]);
    if (w <= 0 || h <= 0 || w > 16384 || h > 16384 || frames < 0 || frames > 100000) {
        fprintf(stderr, "%s: WIDTH and HEIGHT 1-16384, FRAMES 0-100000\n", argv[0]);
        return 2;
    }
    double t0 = now_ms();
    OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, NULL);
    unsigned char *buffer = malloc((size_t)w * h * 4);
    unsigned char *pixels = malloc((size_t)w * h * 4);
    if (!ctx || !buffer || !pixels || !OSMesaMakeCurrent(ctx, buffer, GL_UNSIGNED_BYTE, w, h)) {
        fprintf(stderr, "%s: no OSMesa context\n", argv[0]);
        return 1;
    }

    /* The sphere: (stacks + 1) x (slices + 1) vertices, poles one triangle a slice. */
    const int stacks = 101, slices = 125, row = slices + 1;
    int vertices = (stacks + 1) * row;
    float *pos = malloc(sizeof(float) * 3 * vertices);
    unsigned *idx = malloc(sizeof(unsigned) * 6 * stacks * slices);
    int n = 0;
    for (int i = 0; i <= stacks; i++) {
        float theta = (float)M_PI * i / stacks;
        for (int j = 0; j <= slices; j++) {
            float phi = 2.0f * (float)M_PI * j / slices;
            float *p = pos + 3 * (i * row + j);
            p[0] = sinf(theta) * sinf(phi);
            p[1] = cosf(theta);
            p[2] = sinf(theta) * cosf(phi);
        }
    }
    for (int i = 0; i < stacks; i++) {
        for (int j = 0; j < slices; j++) {
            unsigned a = i * row + j, b = (i + 1) * row + j;
            if (i != 0) {
                idx[n++] = a; idx[n++] = b; idx[n++] = a + 1;
            }
            if (i + 1 != stacks) {
                idx[n++] = a + 1; idx[n++] = b; idx[n++] = b + 1;
            }
        }
    }
    /* Uploaded once, as litmus uploads its mesh once. */
    GLuint buffers[2];
    glGenBuffers(2, buffers);
    glBindBuffer(GL_ARRAY_BUFFER, buffers[0]);
    glBufferData(GL_ARRAY_BUFFER, sizeof(float) * 3 * vertices, pos, GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, buffers[1]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, sizeof(unsigned) * n, idx, GL_STATIC_DRAW);
    glEnableClientState(GL_VERTEX_ARRAY);
    glEnableClientState(GL_NORMAL_ARRAY);
    glVertexPointer(3, GL_FLOAT, 0, (void *)0);
    glNormalPointer(GL_FLOAT, 0, (void *)0); /* the unit position is the normal */

    /* Camera: 45 degrees vertically, near 0.1, far 100, the eye at (0, 0, 3.2). */
    glViewport(0, 0, w, h);
    glMatrixMode(GL_PROJECTION);
    glLoadIdentity();
    double top = 0.1 * tan(22.5 * M_PI / 180.0), right = top * w / h;
    glFrustum(-right, right, -top, top, 0.1, 100.0);
    glMatrixMode(GL_MODELVIEW);
    glLoadIdentity();
    glTranslatef(0.0f, 0.0f, -3.2f);

    /* Lights, given after the view so their positions are in world space. */
    glEnable(GL_LIGHTING);
    glLightModeli(GL_LIGHT_MODEL_LOCAL_VIEWER, GL_TRUE);
    GLfloat global_ambient[] = {0.2f, 0.2f, 0.2f, 1.0f};
    glLightModelfv(GL_LIGHT_MODEL_AMBIENT, global_ambient);
    GLfloat none[] = {0.0f, 0.0f, 0.0f, 1.0f}, white[] = {1.0f, 1.0f, 1.0f, 1.0f};
    GLfloat half[] = {0.5f, 0.5f, 0.5f, 1.0f};
    /* Directional: travelling along (-0.4, -0.5, -0.77), so coming from its opposite. */
    float d = sqrtf(0.4f * 0.4f + 0.5f * 0.5f + 0.77f * 0.77f);
    GLfloat towards[] = {0.4f / d, 0.5f / d, 0.77f / d, 0.0f};
    glEnable(GL_LIGHT0);
    glLightfv(GL_LIGHT0, GL_POSITION, towards);
    glLightfv(GL_LIGHT0, GL_AMBIENT, none);
    glLightfv(GL_LIGHT0, GL_DIFFUSE, white);
    glLightfv(GL_LIGHT0, GL_SPECULAR, white);
    /* Point at (2, 2, 3), half as bright, attenuated 1 + 0.05 d. */
    GLfloat point[] = {2.0f, 2.0f, 3.0f, 1.0f};
    glEnable(GL_LIGHT1);
    glLightfv(GL_LIGHT1, GL_POSITION, point);
    glLightfv(GL_LIGHT1, GL_AMBIENT, none);
    glLightfv(GL_LIGHT1, GL_DIFFUSE, half);
    glLightfv(GL_LIGHT1, GL_SPECULAR, white);
    glLightf(GL_LIGHT1, GL_CONSTANT_ATTENUATION, 1.0f);
    glLightf(GL_LIGHT1, GL_LINEAR_ATTENUATION, 0.05f);
    glLightf(GL_LIGHT1, GL_QUADRATIC_ATTENUATION, 0.0f);
    /* The bench's material: OpenGL's default with a specular of 0.8 and a shininess of 40. */
    GLfloat ambient[] = {0.2f, 0.2f, 0.2f, 1.0f}, diffuse[] = {0.8f, 0.8f, 0.8f, 1.0f};
    GLfloat specular[] = {0.8f, 0.8f, 0.8f, 1.0f};
    glMaterialfv(GL_FRONT_AND_BACK, GL_AMBIENT, ambient);
    glMaterialfv(GL_FRONT_AND_BACK, GL_DIFFUSE, diffuse);
    glMaterialfv(GL_FRONT_AND_BACK, GL_SPECULAR, specular);
    glMaterialfv(GL_FRONT_AND_BACK, GL_EMISSION, none);
    glMaterialf(GL_FRONT_AND_BACK, GL_SHININESS, 40.0f);
    glShadeModel(GL_SMOOTH);
    glEnable(GL_DEPTH_TEST);
    glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
    double setup = now_ms() - t0;

    double *times = malloc(sizeof(double) * (frames + 1));
    for (int f = 0; f <= frames; f++) {
        double t = now_ms();
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glDrawElements(GL_TRIANGLES, n, GL_UNSIGNED_INT, (void *)0);
        glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels);
        times[f] = now_ms() - t;
    }
    if (glGetError() != GL_NO_ERROR) {
        fprintf(stderr, "%s: a GL error\n", argv[0]);
        return 1;
    }
    printf("{\"setup_ms\": %.3f, \"first_frame_ms\": %.3f, \"triangles\": %d, \"frames_ms\": [", setup,
           times[0], n / 3);
    for (int f = 1; f <= frames; f++)
        printf("%s%.3f", f > 1 ? ", " : "", times[f]);
    printf("]}\n");

    if (argc > 4) {
        FILE *out = fopen(argv[4], "wb");
        if (!out) {
            fprintf(stderr, "%s: cannot write %s\n", argv[0], argv[4]);
            return 1;
        }
        fprintf(out, "P6\n%d %d\n255\n", w, h);
        for (int y = h - 1; y >= 0; y--)
            for (int x = 0; x < w; x++)
                fwrite(pixels + 4 * ((size_t)y * w + x), 1, 3, out);
        fclose(out);
    }
    glDeleteBuffers(2, buffers);
    OSMesaDestroyContext(ctx);
    free(times), free(idx), free(pos), free(pixels), free(buffer);
    return 0;
}
