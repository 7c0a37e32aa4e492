<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="ja" sourcelanguage="en">
<context>
    <name></name>
    <message>
        <source>bar %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>bars %1–%2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Set bar %1 to segment %2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Lock %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Unlock %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Clear %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Search bar %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>(search %1)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Mark segment %1 good in bar %2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Unmark segment %1 in bar %2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Generate dance</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Change beat grid</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 BPM</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>first downbeat %1 s</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Change beat grid (%1)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Change settings</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>BeatGridDialog</name>
    <message>
        <source>Beat Grid</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Correct the bar grid when the detected beats are off. Bars then follow the new grid (undoable).</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Set tempo by hand</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Set first downbeat by hand</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>CandidatePanel</name>
    <message>
        <source>Search</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Show six new candidates, chosen from the ones you marked good</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Set</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Assign the selected candidate to the selected bar and lock it</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Bar %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Bars %1–%2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>first page</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>search %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1 marked good</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>locked</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>generated</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>set</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>now: %1 (%2)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>finding candidates…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open a song to start.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Import a BVH folder to get candidate moves.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Click a bar on the timeline to see candidates.</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>MainWindow</name>
    <message>
        <source>Click a bar, press Search. Drop your own BVH folder and song onto the window to use your own.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Click to hide</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Candidates</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Timeline</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;New Project</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Open Project…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Save</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Save &amp;As…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open &amp;Song…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Import BVH Folder…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Export BVH…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Quit</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Undo</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Redo</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Undo</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Redo</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Clear Bar</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Lock Bar</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>U&amp;nlock Bar</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Beat Grid…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Project &amp;Settings…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Play / Pause</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Play Selected &amp;Bars in a Loop</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Loop Bar</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Mark Candidate %1 Good</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Select Candidate %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Search</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>S&amp;et</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Generate</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Cancel Job</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Undo %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Redo %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;File</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Recent &amp;Projects</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Edit</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Play</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Candidates</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;View</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Main</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Cancel</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Demo</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Untitled</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Press Generate to see the whole dance</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>  bar %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>&amp;Pause</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>No audio output: playing on a silent clock</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Unknown error</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Furitsuke</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Audio (*.wav *.flac *.ogg *.mp3 *.oga *.aiff *.aif *.m4a);;All files (*)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Motion libraries (*.sqlite *.db);;All files (*)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Locate %1…</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Every candidate of this bar has been shown.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Searching</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Finding candidates</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Set bars %1–%2 to %3</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open a song and a library with moves before generating.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>The bars or settings changed while generating; press Generate again.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Dance generated: %1 bars, cost %2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Generating</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Generate cancelled</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open Project</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Furitsuke projects (*.furitsuke *.json)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open Song</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Audio (*.wav *.flac *.ogg *.mp3)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Import BVH Folder</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Nothing to export yet: press Generate first.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Export BVH</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>BVH motion (*.bvh)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>(none)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Save changes to this project first?</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1: %2 bars at %3 BPM</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Analysing %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Your moves go into your own library: %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Imported %1 files (%2 unchanged, %3 refused); library has %4 moves</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Some files were refused, e.g. %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Importing motions</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Exported %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Save Project</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Furitsuke projects (*.furitsuke)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Saved %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>The song file %1 has changed since the project was saved; bars may not match the music any more.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Found the moved files; save the project to remember where they are.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Opening %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open the last autosave?</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>%1. Open the project&apos;s last autosave (%2) instead? The damaged file is left as it is.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Open the Autosave</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Rebuild from %1 source file</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Rebuild from %1 source files</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Retry</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Rebuilding imports its %1 BVH files again into a new library; the old file is kept beside it.</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Motion library cannot be opened</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Rebuilt the library %1 from %2 files</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>; the old file is kept as %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>The rebuilt library lacks %1 files, e.g. %2</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Rebuilding %1</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Rebuild cancelled; the library was left as it was</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Rebuilding the dance</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Preparing the demo</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>SettingsDialog</name>
    <message>
        <source>Project Settings</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Search: weight of music match (1) against diversity and your marks (0)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Generate: how strongly the moves follow the music&apos;s intensity (0 = the paper&apos;s method)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Search ρ</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Music weight</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Frame rate</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>TimelineView</name>
    <message>
        <source>time (s)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Click a bar to select it, shift-click for a range; wheel or +/- to zoom, drag to scroll; drag the red line to scrub, the yellow dashed line to move the bar grid</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>First downbeat: drag to move the bar grid</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>empty</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>set and locked</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>generated</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>set, unlocked</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>_Cell</name>
    <message>
        <source>Good</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Mark this move as one you like; Search then finds more like it</source>
        <translation type="unfinished"></translation>
    </message>
</context>
<context>
    <name>win</name>
    <message>
        <source>Something went wrong: %1 (details in %2)</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Restore unsaved changes?</source>
        <translation type="unfinished"></translation>
    </message>
    <message>
        <source>Furitsuke did not close properly last time. Restore the unsaved changes?</source>
        <translation type="unfinished"></translation>
    </message>
</context>
</TS>
