<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE TS>
<TS version="2.1" language="ja" sourcelanguage="en">
<context>
    <name>i18n</name>
    <message>
        <source>bar {bar}</source>
        <translation>{bar} 小節目</translation>
    </message>
    <message>
        <source>bars {first}–{last}</source>
        <translation>{first}〜{last} 小節目</translation>
    </message>
    <message>
        <source>Lock {bars}</source>
        <translation>{bars}をロック</translation>
    </message>
    <message>
        <source>Unlock {bars}</source>
        <translation>{bars}のロックを解除</translation>
    </message>
    <message>
        <source>Clear {bars}</source>
        <translation>{bars}をクリア</translation>
    </message>
    <message>
        <source>Search bar {bar}</source>
        <translation>{bar} 小節目を検索</translation>
    </message>
    <message>
        <source>(search {number})</source>
        <translation>（{number} 回目の検索）</translation>
    </message>
    <message>
        <source>Set bar {bar} to segment {segment}</source>
        <translation>{bar} 小節目を {segment} に設定</translation>
    </message>
    <message>
        <source>Mark segment {segment} good in bar {bar}</source>
        <translation>{bar} 小節目のモーション {segment} に「良い」を付ける</translation>
    </message>
    <message>
        <source>Unmark segment {segment} in bar {bar}</source>
        <translation>{bar} 小節目のモーション {segment} の「良い」を外す</translation>
    </message>
    <message>
        <source>Generate dance</source>
        <translation>ダンスを生成</translation>
    </message>
    <message>
        <source>Change beat grid</source>
        <translation>拍グリッドを変更</translation>
    </message>
    <message>
        <source>{bpm} BPM</source>
        <translation>{bpm} BPM</translation>
    </message>
    <message>
        <source>first downbeat {seconds} s</source>
        <translation>最初の強拍 {seconds} 秒</translation>
    </message>
    <message>
        <source>Change beat grid ({change})</source>
        <translation>拍グリッドを変更（{change}）</translation>
    </message>
    <message>
        <source>Change settings</source>
        <translation>設定を変更</translation>
    </message>
    <message>
        <source>Something went wrong: {problem} (details in {log})</source>
        <translation>問題が発生しました: {problem}（詳細は {log}）</translation>
    </message>
    <message>
        <source>Restore unsaved changes?</source>
        <translation>保存していない変更を復元しますか？</translation>
    </message>
    <message>
        <source>Furitsuke did not close properly last time. Restore the unsaved changes?</source>
        <translation>前回 Furitsuke は正しく終了しませんでした。保存していない変更を復元しますか？</translation>
    </message>
    <message>
        <source>Good</source>
        <translation>良い</translation>
    </message>
    <message>
        <source>Mark this move as one you like; Search then finds more like it</source>
        <translation>このモーションに「良い」の印を付けます。検索すると、これに似たモーションが見つかります</translation>
    </message>
    <message>
        <source>Search</source>
        <translation>検索</translation>
    </message>
    <message>
        <source>Show six new candidates, chosen from the ones you marked good</source>
        <translation>「良い」を付けたモーションをもとに、新しい候補を 6 つ表示します</translation>
    </message>
    <message>
        <source>Set</source>
        <translation>決定</translation>
    </message>
    <message>
        <source>Assign the selected candidate to the selected bar and lock it</source>
        <translation>選んだ候補を選んだ小節に入れて、ロックします</translation>
    </message>
    <message>
        <source>Bar {bar}</source>
        <translation>{bar} 小節目</translation>
    </message>
    <message>
        <source>Bars {first}–{last}</source>
        <translation>{first}〜{last} 小節目</translation>
    </message>
    <message>
        <source>first page</source>
        <translation>最初の候補</translation>
    </message>
    <message>
        <source>search {number}</source>
        <translation>{number} 回目の検索</translation>
    </message>
    <message>
        <source>{count} marked good</source>
        <translation>「良い」{count} 個</translation>
    </message>
    <message>
        <source>locked</source>
        <translation>ロック</translation>
    </message>
    <message>
        <source>generated</source>
        <translation>自動生成</translation>
    </message>
    <message>
        <source>set</source>
        <translation>決定済み</translation>
    </message>
    <message>
        <source>now: {move} ({how})</source>
        <translation>現在: {move}（{how}）</translation>
    </message>
    <message>
        <source>finding candidates…</source>
        <translation>候補を探しています…</translation>
    </message>
    <message>
        <source>Open a song to start.</source>
        <translation>まず曲を開いてください。</translation>
    </message>
    <message>
        <source>Import a BVH folder to get candidate moves.</source>
        <translation>BVH フォルダーを取り込むと、候補のモーションが出ます。</translation>
    </message>
    <message>
        <source>Click a bar on the timeline to see candidates.</source>
        <translation>タイムラインの小節をクリックすると、候補が出ます。</translation>
    </message>
    <message>
        <source>Beat Grid</source>
        <translation>拍グリッド</translation>
    </message>
    <message>
        <source>Correct the bar grid when the detected beats are off. Bars then follow the new grid (undoable).</source>
        <translation>検出した拍がずれているときに、小節の区切りを直します。小節は新しいグリッドに合わせて並び直します（元に戻せます）。</translation>
    </message>
    <message>
        <source>Set tempo by hand</source>
        <translation>テンポを手で指定</translation>
    </message>
    <message>
        <source>Set first downbeat by hand</source>
        <translation>最初の強拍を手で指定</translation>
    </message>
    <message>
        <source>Project Settings</source>
        <translation>プロジェクト設定</translation>
    </message>
    <message>
        <source>Search: weight of music match (1) against diversity and your marks (0)</source>
        <translation>検索: 曲との一致（1）と、候補の多様さ・付けた印（0）の重み</translation>
    </message>
    <message>
        <source>Generate: how strongly the moves follow the music&apos;s intensity (0 = the paper&apos;s method)</source>
        <translation>生成: モーションを曲の強弱にどれだけ合わせるか（0 = 論文の方法）</translation>
    </message>
    <message>
        <source>Search ρ</source>
        <translation>検索の ρ</translation>
    </message>
    <message>
        <source>Music weight</source>
        <translation>曲の強弱の重み</translation>
    </message>
    <message>
        <source>Frame rate</source>
        <translation>フレームレート</translation>
    </message>
    <message>
        <source>Click a bar, press Search. Drop your own BVH folder and song onto the window to use your own.</source>
        <translation>小節をクリックして「検索」を押してください。自分の BVH フォルダーや曲をウィンドウにドロップすると、それを使えます。</translation>
    </message>
    <message>
        <source>Click to hide</source>
        <translation>クリックで閉じる</translation>
    </message>
    <message>
        <source>Candidates</source>
        <translation>候補</translation>
    </message>
    <message>
        <source>Timeline</source>
        <translation>タイムライン</translation>
    </message>
    <message>
        <source>&amp;New Project</source>
        <translation>新規プロジェクト(&amp;N)</translation>
    </message>
    <message>
        <source>&amp;Open Project…</source>
        <translation>プロジェクトを開く(&amp;O)…</translation>
    </message>
    <message>
        <source>&amp;Save</source>
        <translation>保存(&amp;S)</translation>
    </message>
    <message>
        <source>Save &amp;As…</source>
        <translation>名前を付けて保存(&amp;A)…</translation>
    </message>
    <message>
        <source>Open &amp;Song…</source>
        <translation>曲を開く(&amp;S)…</translation>
    </message>
    <message>
        <source>&amp;Import BVH Folder…</source>
        <translation>BVH フォルダーを取り込む(&amp;I)…</translation>
    </message>
    <message>
        <source>&amp;Export BVH…</source>
        <translation>BVH を書き出す(&amp;E)…</translation>
    </message>
    <message>
        <source>&amp;Quit</source>
        <translation>終了(&amp;Q)</translation>
    </message>
    <message>
        <source>&amp;Undo</source>
        <translation>元に戻す(&amp;U)</translation>
    </message>
    <message>
        <source>&amp;Redo</source>
        <translation>やり直し(&amp;R)</translation>
    </message>
    <message>
        <source>Undo</source>
        <translation>元に戻す</translation>
    </message>
    <message>
        <source>Redo</source>
        <translation>やり直し</translation>
    </message>
    <message>
        <source>&amp;Clear Bar</source>
        <translation>小節をクリア(&amp;C)</translation>
    </message>
    <message>
        <source>&amp;Lock Bar</source>
        <translation>小節をロック(&amp;L)</translation>
    </message>
    <message>
        <source>U&amp;nlock Bar</source>
        <translation>小節のロックを解除(&amp;N)</translation>
    </message>
    <message>
        <source>&amp;Beat Grid…</source>
        <translation>拍グリッド(&amp;B)…</translation>
    </message>
    <message>
        <source>Project &amp;Settings…</source>
        <translation>プロジェクト設定(&amp;S)…</translation>
    </message>
    <message>
        <source>&amp;Play / Pause</source>
        <translation>再生 / 一時停止(&amp;P)</translation>
    </message>
    <message>
        <source>Play Selected &amp;Bars in a Loop</source>
        <translation>選んだ小節をループ再生(&amp;B)</translation>
    </message>
    <message>
        <source>Loop Bar</source>
        <translation>小節ループ</translation>
    </message>
    <message>
        <source>Mark Candidate {number} Good</source>
        <translation>候補 {number} に「良い」を付ける</translation>
    </message>
    <message>
        <source>Select Candidate {number}</source>
        <translation>候補 {number} を選ぶ</translation>
    </message>
    <message>
        <source>&amp;Search</source>
        <translation>検索(&amp;S)</translation>
    </message>
    <message>
        <source>S&amp;et</source>
        <translation>決定(&amp;E)</translation>
    </message>
    <message>
        <source>&amp;Generate</source>
        <translation>生成(&amp;G)</translation>
    </message>
    <message>
        <source>Cancel Job</source>
        <translation>処理を中止</translation>
    </message>
    <message>
        <source>Undo {action}</source>
        <translation>元に戻す: {action}</translation>
    </message>
    <message>
        <source>Redo {action}</source>
        <translation>やり直し: {action}</translation>
    </message>
    <message>
        <source>&amp;File</source>
        <translation>ファイル(&amp;F)</translation>
    </message>
    <message>
        <source>Recent &amp;Projects</source>
        <translation>最近使ったプロジェクト(&amp;P)</translation>
    </message>
    <message>
        <source>&amp;Edit</source>
        <translation>編集(&amp;E)</translation>
    </message>
    <message>
        <source>&amp;Play</source>
        <translation>再生(&amp;P)</translation>
    </message>
    <message>
        <source>&amp;Candidates</source>
        <translation>候補(&amp;C)</translation>
    </message>
    <message>
        <source>&amp;View</source>
        <translation>表示(&amp;V)</translation>
    </message>
    <message>
        <source>Main</source>
        <translation>メイン</translation>
    </message>
    <message>
        <source>Cancel</source>
        <translation>キャンセル</translation>
    </message>
    <message>
        <source>Demo</source>
        <translation>デモ</translation>
    </message>
    <message>
        <source>Untitled</source>
        <translation>無題</translation>
    </message>
    <message>
        <source>Press Generate to see the whole dance</source>
        <translation>「生成」を押すと、ダンス全体を見られます</translation>
    </message>
    <message>
        <source>  bar {bar}</source>
        <translation>  {bar} 小節目</translation>
    </message>
    <message>
        <source>&amp;Pause</source>
        <translation>一時停止(&amp;P)</translation>
    </message>
    <message>
        <source>No audio output: playing on a silent clock</source>
        <translation>音声を出力できません: 音なしで再生しています</translation>
    </message>
    <message>
        <source>Unknown error</source>
        <translation>不明なエラー</translation>
    </message>
    <message>
        <source>Furitsuke</source>
        <translation>Furitsuke</translation>
    </message>
    <message>
        <source>Audio (*.wav *.flac *.ogg *.mp3 *.oga *.aiff *.aif *.m4a);;All files (*)</source>
        <translation>音声 (*.wav *.flac *.ogg *.mp3 *.oga *.aiff *.aif *.m4a);;すべてのファイル (*)</translation>
    </message>
    <message>
        <source>Motion libraries (*.sqlite *.db);;All files (*)</source>
        <translation>モーションライブラリ (*.sqlite *.db);;すべてのファイル (*)</translation>
    </message>
    <message>
        <source>Locate {name}…</source>
        <translation>{name} の場所を指定…</translation>
    </message>
    <message>
        <source>{path}: not found (or not a file)</source>
        <translation>{path}: 見つかりません（またはファイルではありません）</translation>
    </message>
    <message>
        <source>Every candidate of this bar has been shown.</source>
        <translation>この小節の候補はすべて表示しました。</translation>
    </message>
    <message>
        <source>Searching</source>
        <translation>検索中</translation>
    </message>
    <message>
        <source>Finding candidates</source>
        <translation>候補を探しています</translation>
    </message>
    <message>
        <source>Set bars {first}–{last} to {move}</source>
        <translation>{first}〜{last} 小節目を {move} に設定</translation>
    </message>
    <message>
        <source>Open a song and a library with moves before generating.</source>
        <translation>生成する前に、曲とモーションの入ったライブラリを開いてください。</translation>
    </message>
    <message>
        <source>The bars or settings changed while generating; press Generate again.</source>
        <translation>生成中に小節か設定が変わりました。もう一度「生成」を押してください。</translation>
    </message>
    <message numerus="yes">
        <source>Dance generated: %n bars, cost {cost}</source>
        <translation>
            <numerusform>ダンスを生成しました: %n 小節、コスト {cost}</numerusform>
        </translation>
    </message>
    <message>
        <source>Generating</source>
        <translation>生成中</translation>
    </message>
    <message>
        <source>Generate cancelled</source>
        <translation>生成を中止しました</translation>
    </message>
    <message>
        <source>Open Project</source>
        <translation>プロジェクトを開く</translation>
    </message>
    <message>
        <source>Furitsuke projects (*.furitsuke *.json)</source>
        <translation>Furitsuke プロジェクト (*.furitsuke *.json)</translation>
    </message>
    <message>
        <source>Open Song</source>
        <translation>曲を開く</translation>
    </message>
    <message>
        <source>Audio (*.wav *.flac *.ogg *.mp3)</source>
        <translation>音声 (*.wav *.flac *.ogg *.mp3)</translation>
    </message>
    <message>
        <source>Import BVH Folder</source>
        <translation>BVH フォルダーを取り込む</translation>
    </message>
    <message>
        <source>Nothing to export yet: press Generate first.</source>
        <translation>まだ書き出すものがありません。先に「生成」を押してください。</translation>
    </message>
    <message>
        <source>Export BVH</source>
        <translation>BVH を書き出す</translation>
    </message>
    <message>
        <source>BVH motion (*.bvh)</source>
        <translation>BVH モーション (*.bvh)</translation>
    </message>
    <message>
        <source>(none)</source>
        <translation>（なし）</translation>
    </message>
    <message>
        <source>Save changes to this project first?</source>
        <translation>先にこのプロジェクトの変更を保存しますか？</translation>
    </message>
    <message>
        <source>{path}: not a project, song (wav/flac/ogg/mp3) or BVH file/folder</source>
        <translation>{path}: プロジェクト、曲（wav/flac/ogg/mp3）、BVH ファイル・フォルダーのどれでもありません</translation>
    </message>
    <message numerus="yes">
        <source>{song}: %n bars at {bpm} BPM</source>
        <translation>
            <numerusform>{song}: %n 小節、テンポ {bpm} BPM</numerusform>
        </translation>
    </message>
    <message>
        <source>Analysing {name}</source>
        <translation>{name} を解析中</translation>
    </message>
    <message>
        <source>Your moves go into your own library: {path}</source>
        <translation>取り込んだモーションは自分のライブラリに入ります: {path}</translation>
    </message>
    <message numerus="yes">
        <source>Imported %n files ({unchanged} unchanged, {refused} refused); library has {moves} moves</source>
        <translation>
            <numerusform>%n 個のファイルを取り込みました（変更なし {unchanged}、取り込めず {refused}）。ライブラリのモーションは {moves} 個です</numerusform>
        </translation>
    </message>
    <message>
        <source>Some files were refused, e.g. {example}</source>
        <translation>取り込めなかったファイルがあります。例: {example}</translation>
    </message>
    <message>
        <source>Importing motions</source>
        <translation>モーションを取り込み中</translation>
    </message>
    <message>
        <source>Exported {path}</source>
        <translation>{path} に書き出しました</translation>
    </message>
    <message>
        <source>Save Project</source>
        <translation>プロジェクトを保存</translation>
    </message>
    <message>
        <source>Furitsuke projects (*.furitsuke)</source>
        <translation>Furitsuke プロジェクト (*.furitsuke)</translation>
    </message>
    <message>
        <source>Saved {path}</source>
        <translation>{path} に保存しました</translation>
    </message>
    <message>
        <source>{path}: the project&apos;s motion library was not found</source>
        <translation>{path}: プロジェクトのモーションライブラリが見つかりません</translation>
    </message>
    <message>
        <source>{path}: the project&apos;s song was not found</source>
        <translation>{path}: プロジェクトの曲が見つかりません</translation>
    </message>
    <message>
        <source>The song file {name} has changed since the project was saved; bars may not match the music any more.</source>
        <translation>曲のファイル {name} は、プロジェクトを保存した後に変更されています。小節が曲と合わなくなっているかもしれません。</translation>
    </message>
    <message>
        <source>Found the moved files; save the project to remember where they are.</source>
        <translation>移動したファイルが見つかりました。新しい場所を覚えさせるには、プロジェクトを保存してください。</translation>
    </message>
    <message>
        <source>Opening {name}</source>
        <translation>{name} を開いています</translation>
    </message>
    <message>
        <source>Open the last autosave?</source>
        <translation>最後の自動保存を開きますか？</translation>
    </message>
    <message>
        <source>{problem}. Open the project&apos;s last autosave ({when}) instead? The damaged file is left as it is.</source>
        <translation>{problem}。代わりにこのプロジェクトの最後の自動保存（{when}）を開きますか？ 壊れたファイルはそのまま残します。</translation>
    </message>
    <message>
        <source>Open the Autosave</source>
        <translation>自動保存を開く</translation>
    </message>
    <message numerus="yes">
        <source>Rebuild from %n source files</source>
        <translation>
            <numerusform>元の %n 個のファイルから再構築</numerusform>
        </translation>
    </message>
    <message>
        <source>Retry</source>
        <translation>再試行</translation>
    </message>
    <message numerus="yes">
        <source>Rebuilding imports its %n BVH files again into a new library; the old file is kept beside it.</source>
        <translation>
            <numerusform>再構築では、%n 個の BVH ファイルを新しいライブラリにもう一度取り込みます。古いファイルは隣に残します。</numerusform>
        </translation>
    </message>
    <message>
        <source>Motion library cannot be opened</source>
        <translation>モーションライブラリを開けません</translation>
    </message>
    <message numerus="yes">
        <source>Rebuilt the library {name} from %n files</source>
        <translation>
            <numerusform>ライブラリ {name} を %n 個のファイルから再構築しました</numerusform>
        </translation>
    </message>
    <message>
        <source>; the old file is kept as {name}</source>
        <translation>。古いファイルは {name} として残してあります</translation>
    </message>
    <message numerus="yes">
        <source>The rebuilt library lacks %n files, e.g. {example}</source>
        <translation>
            <numerusform>再構築したライブラリには %n 個のファイルが入っていません。例: {example}</numerusform>
        </translation>
    </message>
    <message>
        <source>Rebuilding {name}</source>
        <translation>{name} を再構築中</translation>
    </message>
    <message>
        <source>Rebuild cancelled; the library was left as it was</source>
        <translation>再構築を中止しました。ライブラリは元のままです</translation>
    </message>
    <message>
        <source>Rebuilding the dance</source>
        <translation>ダンスを作り直しています</translation>
    </message>
    <message>
        <source>Preparing the demo</source>
        <translation>デモを準備中</translation>
    </message>
    <message>
        <source>time (s)</source>
        <translation>時間（秒）</translation>
    </message>
    <message>
        <source>Click a bar to select it, shift-click for a range; wheel or +/- to zoom, drag to scroll; drag the red line to scrub, the yellow dashed line to move the bar grid</source>
        <translation>小節をクリックで選択、Shift+クリックで範囲選択。ホイールか +/- でズーム、ドラッグでスクロール。赤い線をドラッグで再生位置を移動、黄色の破線をドラッグで小節グリッドを移動</translation>
    </message>
    <message>
        <source>First downbeat: drag to move the bar grid</source>
        <translation>最初の強拍: ドラッグで小節グリッドを移動</translation>
    </message>
    <message>
        <source>empty</source>
        <translation>空き</translation>
    </message>
    <message>
        <source>set and locked</source>
        <translation>決定・ロック</translation>
    </message>
    <message>
        <source>set, unlocked</source>
        <translation>決定・ロックなし</translation>
    </message>
    <message>
        <source>{move} mirrored</source>
        <translation>{move}（左右反転）</translation>
    </message>
</context>
</TS>
