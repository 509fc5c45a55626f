"""``.. pluginparameters::``: a plugin's parameter table in Mitsuba 3's format — a two-level bullet
list, one item per parameter with its name, its type (``|float|``) and what it does — rendered as a
table with a header, as Mitsuba's documentation renders its plugins."""

from docutils.parsers.rst.directives.tables import ListTable
from docutils.statemachine import StringList

HEADER = ["* - Parameter", "  - Type", "  - Description"]


class PluginParameters(ListTable):
    """A list table with Mitsuba's header row."""

    option_spec = {}

    def run(self):
        self.options["header-rows"] = 1
        self.options["widths"] = [18, 10, 72]
        self.content = StringList(HEADER + [""] + list(self.content), items=None)
        return super().run()


def setup(app):
    app.add_directive("pluginparameters", PluginParameters)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
