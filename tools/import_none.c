/* Scenes in a build without Assimp: recognised, then refused with the reason. */
#define _POSIX_C_SOURCE 200809L
#include <string.h>
#include <strings.h>

#include "cli.h"
#include "import.h"

static int missing(const char *path)
{
    cli_error("%s: this meshwave was built without Assimp, which reads this format "
              "(install libassimp-dev and rebuild; meson -Dassimp=enabled makes it required)",
              cli_display_name(path, 0));
    return CLI_FAIL;
}

int import_available(void)
{
    return 0;
}

int import_claims(const char *path)
{
    static const char *const ext[] = {".fbx", ".gltf", ".glb", ".dae", ".x", ".md2", ".md3",
                                      ".md5mesh", ".ms3d", ".b3d", ".blend", ".3ds", ".smd",
                                      ".ase", ".lwo", ".ogex"};
    const char *dot = strrchr(path, '.');
    for (size_t i = 0; dot && i < sizeof ext / sizeof ext[0]; i++)
        if (strcasecmp(dot, ext[i]) == 0)
            return 1;
    return 0;
}

int import_bake(mw_anim *a, const char *path, const import_opts *o)
{
    (void)o;
    memset(a, 0, sizeof *a);
    return missing(path);
}

int import_info(const char *path, int json)
{
    (void)json;
    return missing(path);
}
