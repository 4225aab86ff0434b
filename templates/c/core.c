/*
{%- for line in banner %}
 *{{ line }}
{%- endfor %}
 */
#include "{{ name }}.h"
{{ helpers }}
{{ params }}void {{ name }}_init({{ name }}_state *state)
{
{{ init }}}

void {{ name }}_step({{ name }}_state *state, const {{ name }}_in *in, {{ name }}_out *out)
{
{{ step }}}
