// OpenCSG side-by-side harness for chiaroscuro's CSG models.
//
// The same EGL set-up as ../../../shared/peers/opencsg/ocsg_bench.cpp (Mesa surfaceless pbuffer, own
// RGBA8 + DEPTH24_STENCIL8 framebuffer, llvmpipe), but the primitives come from a file written by
// run.py — the very triangles chiaroscuro draws — so both libraries render identical geometry.
//
// File format (little endian): "OCSG" u32 version=1, u32 primitive count; per primitive:
//   u32 operation (0 intersection, 1 subtraction), u32 convexity, u32 vertex count V, u32 triangle count T,
//   f32[V*3] positions (world, y up), f32[V*3] normals, u32[T*3] indices.
//
// usage: ocsg_models SIZE FRAMES MODEL.bin [PREFIX]
// prints one line per algorithm and shading: "RESULT <name> <render median ms> <render min ms> <frame median ms>
// <frame median process CPU ms>" (std::clock: this process's CPU time, llvmpipe's threads included); <name> is
// the algorithm setting, with "/pixel" when the shading pass lights per pixel (perPixelProgram) rather than
// by the fixed-function pipeline.
#include <cmath>
#include <GL/glew.h>
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glu.h>
#include <opencsg.h>
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

struct ListPrimitive : public OpenCSG::Primitive {
    GLuint list;
    ListPrimitive(GLuint l, OpenCSG::Operation op, unsigned convexity) : OpenCSG::Primitive(op, convexity), list(l) {}
    void render() override { glCallList(list); }
};

static bool readAll(FILE* f, void* dst, size_t n) { return fread(dst, 1, n, f) == n; }

static std::vector<OpenCSG::Primitive*> loadModel(const char* path) {
    std::vector<OpenCSG::Primitive*> prims;
    FILE* f = fopen(path, "rb");
    if (!f) { fprintf(stderr, "cannot open %s\n", path); exit(1); }
    char magic[4]; uint32_t version, count;
    if (!readAll(f, magic, 4) || !readAll(f, &version, 4) || !readAll(f, &count, 4) || version != 1) {
        fprintf(stderr, "%s: not an OCSG v1 file\n", path); exit(1);
    }
    for (uint32_t p = 0; p < count; ++p) {
        uint32_t hdr[4];
        if (!readAll(f, hdr, sizeof hdr)) { fprintf(stderr, "truncated\n"); exit(1); }
        std::vector<float> pos(hdr[2] * 3), nrm(hdr[2] * 3);
        std::vector<uint32_t> idx(hdr[3] * 3);
        if (!readAll(f, pos.data(), pos.size() * 4) || !readAll(f, nrm.data(), nrm.size() * 4) ||
            !readAll(f, idx.data(), idx.size() * 4)) { fprintf(stderr, "truncated\n"); exit(1); }
        GLuint list = glGenLists(1);
        glNewList(list, GL_COMPILE);
        glBegin(GL_TRIANGLES);
        for (size_t k = 0; k < idx.size(); ++k) { glNormal3fv(&nrm[3 * idx[k]]); glVertex3fv(&pos[3 * idx[k]]); }
        glEnd();
        glEndList();
        prims.push_back(new ListPrimitive(list, hdr[0] == 0 ? OpenCSG::Intersection : OpenCSG::Subtraction, hdr[1]));
    }
    fclose(f);
    return prims;
}

// The shading pass's second setting ("<algorithm>/pixel" rows): Blinn-Phong per pixel, as chiaroscuro shades, in
// place of the fixed-function pipeline's per-vertex (Gouraud) lighting with no specular term; its output is
// gamma-encoded as chiaroscuro's 8-bit frame is (so its pictures look lighter than the fixed-function ones).  ftransform()
// keeps the position invariant with OpenCSG's fixed-function depth passes, so depth `equal` still holds.
static GLuint compile(GLenum kind, const char* text) {
    GLuint sh = glCreateShader(kind);
    glShaderSource(sh, 1, &text, nullptr); glCompileShader(sh);
    GLint ok = 0; glGetShaderiv(sh, GL_COMPILE_STATUS, &ok);
    if (!ok) { char log[2048]; glGetShaderInfoLog(sh, sizeof log, nullptr, log); fprintf(stderr, "GLSL: %s\n", log); exit(1); }
    return sh;
}

static GLuint perPixelProgram() {
    const char* vs = "#version 120\n"
        "varying vec3 n; varying vec3 v; varying vec4 col;\n"
        "void main() { n = gl_NormalMatrix * gl_Normal; v = vec3(gl_ModelViewMatrix * gl_Vertex); col = gl_Color;\n"
        "  gl_Position = ftransform(); }\n";
    const char* fs = "#version 120\n"
        "varying vec3 n; varying vec3 v; varying vec4 col;\n"
        "void main() { vec3 N = normalize(gl_FrontFacing ? n : -n); vec3 L = normalize(gl_LightSource[0].position.xyz);\n"
        "  vec3 H = normalize(L + normalize(-v)); float d = max(dot(N, L), 0.0);\n"
        "  float s = d > 0.0 ? pow(max(dot(N, H), 0.0), 48.0) : 0.0;\n"
        "  vec3 c = col.rgb * (0.15 + d) + vec3(0.5, 0.5, 0.4) * s;\n"
        "  gl_FragColor = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0); }\n";
    GLuint p = glCreateProgram();
    glAttachShader(p, compile(GL_VERTEX_SHADER, vs)); glAttachShader(p, compile(GL_FRAGMENT_SHADER, fs));
    glLinkProgram(p);
    GLint ok = 0; glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) { fprintf(stderr, "GLSL link failed\n"); exit(1); }
    return p;
}

int main(int argc, char** argv) {
    if (argc < 4) { fprintf(stderr, "usage: ocsg_models SIZE FRAMES MODEL.bin [PREFIX]\n"); return 2; }
    int S = atoi(argv[1]), FR = atoi(argv[2]);
    const char* prefix = argc > 4 ? argv[4] : nullptr;
    PFNEGLGETPLATFORMDISPLAYEXTPROC getPD = (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    EGLDisplay dpy = getPD ? getPD(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr) : eglGetDisplay(EGL_DEFAULT_DISPLAY);
    EGLint maj, min;
    if (!eglInitialize(dpy, &maj, &min)) { fprintf(stderr, "eglInitialize failed\n"); return 1; }
    const EGLint cfgAttr[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                              EGL_ALPHA_SIZE, 8, EGL_DEPTH_SIZE, 24, EGL_STENCIL_SIZE, 8, EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig cfg; EGLint ncfg = 0;
    eglChooseConfig(dpy, cfgAttr, &cfg, 1, &ncfg);
    eglBindAPI(EGL_OPENGL_API);
    EGLSurface surf = EGL_NO_SURFACE;
    if (ncfg > 0) { const EGLint pb[] = {EGL_WIDTH, S, EGL_HEIGHT, S, EGL_NONE}; surf = eglCreatePbufferSurface(dpy, cfg, pb); }
    EGLContext ctx = eglCreateContext(dpy, ncfg > 0 ? cfg : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, nullptr);
    if (!eglMakeCurrent(dpy, surf, surf, ctx)) { fprintf(stderr, "eglMakeCurrent failed\n"); return 1; }
    glewInit();  // GLEW_ERROR_NO_GLX_DISPLAY under EGL; the GL entry points are loaded anyway
    printf("INFO GL %s | %s\n", glGetString(GL_VERSION), glGetString(GL_RENDERER));
    GLuint fbo, rbC, rbDS;
    glGenFramebuffers(1, &fbo); glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glGenRenderbuffers(1, &rbC); glBindRenderbuffer(GL_RENDERBUFFER, rbC); glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, S, S);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rbC);
    glGenRenderbuffers(1, &rbDS); glBindRenderbuffer(GL_RENDERBUFFER, rbDS); glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, S, S);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, rbDS);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) { fprintf(stderr, "FBO incomplete\n"); return 1; }
    glViewport(0, 0, S, S);
    std::vector<OpenCSG::Primitive*> prims = loadModel(argv[3]);
    // The view of chiaroscuro's csg-* demo scenes: gluPerspective(40, 1, 0.5, 20), gluLookAt(3, 2.5, 4.5).
    glMatrixMode(GL_PROJECTION); glLoadIdentity(); gluPerspective(40.0, 1.0, 0.5, 20.0);
    glMatrixMode(GL_MODELVIEW); glLoadIdentity(); gluLookAt(3.0, 2.5, 4.5, 0, 0, 0, 0, 1, 0);
    GLfloat lp[] = {0.5f, 1.0f, 1.0f, 0.0f}; glLightfv(GL_LIGHT0, GL_POSITION, lp); glEnable(GL_LIGHT0);
    // OCSG_ORBIT_DEG: the eye turns about the y axis by this many degrees a frame (every frame a new view), as
    // run.py --orbit turns chiaroscuro's; the light stays put in the world.
    const char* orbitEnv = getenv("OCSG_ORBIT_DEG");
    double orbit = orbitEnv ? atof(orbitEnv) : 0.0;
    glLightModeli(GL_LIGHT_MODEL_TWO_SIDE, GL_TRUE); glEnable(GL_NORMALIZE); glEnable(GL_DEPTH_TEST);
    glClearColor(1, 1, 1, 1);
    struct Cfg { const char* name; int algo, dc; } cfgs[] = {
        {"Goldfeather", OpenCSG::Goldfeather, OpenCSG::NoDepthComplexitySampling},
        {"Goldfeather+OQ", OpenCSG::Goldfeather, OpenCSG::OcclusionQuery},
        {"Goldfeather+DC", OpenCSG::Goldfeather, OpenCSG::DepthComplexitySampling},
        {"SCS", OpenCSG::SCS, OpenCSG::NoDepthComplexitySampling},
        {"SCS+OQ", OpenCSG::SCS, OpenCSG::OcclusionQuery},
        {"SCS+DC", OpenCSG::SCS, OpenCSG::DepthComplexitySampling}};
    GLuint perPixel = perPixelProgram();
    for (auto& c : cfgs)
    for (int shading = 0; shading < 2; ++shading) {  // each setting's two shadings back to back (no run-order bias)
        OpenCSG::setOption(OpenCSG::AlgorithmSetting, c.algo);
        OpenCSG::setOption(OpenCSG::DepthComplexitySetting, c.dc);
        char name[64]; snprintf(name, sizeof name, "%s%s", c.name, shading ? "/pixel" : "");
        std::vector<double> tcsg, tframe, tcpu;
        for (int f = 0; f < FR + 3; ++f) {
            if (orbit != 0.0) {
                double a = orbit * f * 3.14159265358979323846 / 180.0, c = cos(a), sn = sin(a);
                glMatrixMode(GL_MODELVIEW); glLoadIdentity();
                gluLookAt(3.0 * c - 4.5 * sn, 2.5, 3.0 * sn + 4.5 * c, 0, 0, 0, 0, 1, 0);
                glLightfv(GL_LIGHT0, GL_POSITION, lp);
            }
            std::clock_t c0 = std::clock();
            auto t0 = std::chrono::steady_clock::now();
            glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
            OpenCSG::render(prims);
            glFinish();
            auto t1 = std::chrono::steady_clock::now();
            glDepthFunc(GL_EQUAL); glEnable(GL_LIGHTING); glEnable(GL_COLOR_MATERIAL);
            if (shading) glUseProgram(perPixel);
            for (auto p : prims) {
                if (p->getOperation() == OpenCSG::Intersection) glColor3f(1.0f, 0.85f, 0.2f); else glColor3f(0.6f, 0.85f, 0.3f);
                p->render();
            }
            if (shading) glUseProgram(0);
            glDisable(GL_LIGHTING); glDepthFunc(GL_LESS);
            glFinish();
            auto t2 = std::chrono::steady_clock::now();
            if (f >= 3) {
                tcsg.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
                tframe.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
                tcpu.push_back(1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC);
            }
        }
        std::sort(tcsg.begin(), tcsg.end()); std::sort(tframe.begin(), tframe.end()); std::sort(tcpu.begin(), tcpu.end());
        printf("RESULT %s %.3f %.3f %.3f %.3f\n", name, tcsg[tcsg.size() / 2], tcsg[0], tframe[tframe.size() / 2],
               tcpu[tcpu.size() / 2]);
        if (prefix) {
            std::vector<unsigned char> px(S * S * 3);
            glPixelStorei(GL_PACK_ALIGNMENT, 1);
            glReadPixels(0, 0, S, S, GL_RGB, GL_UNSIGNED_BYTE, px.data());
            char fn[512]; snprintf(fn, sizeof fn, "%s_%s.ppm", prefix, shading ? (std::string(c.name) + "-pixel").c_str() : c.name);
            FILE* out = fopen(fn, "wb"); fprintf(out, "P6\n%d %d\n255\n", S, S);
            for (int y = S - 1; y >= 0; --y) fwrite(&px[y * S * 3], 1, S * 3, out);
            fclose(out);
        }
        fflush(stdout);
    }
    return 0;
}
